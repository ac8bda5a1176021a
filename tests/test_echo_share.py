"""The noise-free echoes a process shares between the runs of one scenario (the seeds): the same
bytes as computing them, read-only, one scenario at a time, bounded (ChannelEmulator.echo_on_tones)."""

import numpy as np
import pytest
from conftest import run_config

from isac_cli.channel import emulator as emu
from isac_cli.channel.scene import Scene

SCENE = Scene(name="flat")


@pytest.fixture(autouse=True)
def fresh_share():
    emu._SHARED.clear()
    yield
    emu._SHARED.clear()


def _kept(key=None) -> dict:
    """The kept echoes of one scenario key (default: the only one)."""
    if key is None:
        [key] = list(emu._SHARED.by_key)
    return emu._SHARED.by_key[key]


def _front_bytes(em, seed, cpis=(0, 5, 9)):
    return b"".join(em.front(c, seed).estimates[0].tobytes() for c in cpis)


def test_shared_echoes_give_every_seed_the_bytes_it_computes_alone():
    cfg = run_config(impairments=dict(cfo_hz=1.5, cfo_random_phase=True, timing_cpi_sigma_s=5e-9))
    alone = {s: _front_bytes(emu.ChannelEmulator(cfg, SCENE), s) for s in (1, 2)}
    assert not emu._SHARED.by_key  # not shared unless asked
    shared = {s: _front_bytes(emu.ChannelEmulator(cfg, SCENE, share_echoes=True), s) for s in (1, 2)}
    assert shared == alone and alone[1] != alone[2]
    assert len(_kept()) == 3
    he = next(iter(_kept().values()))
    assert he.dtype == emu.SRS_CHANNEL_DTYPE and not he.flags.writeable
    # each kept echo owns its buffer, so the bytes counted are the bytes held
    assert all(a.base is None for a in _kept().values())
    assert emu._SHARED.bytes == sum(a.nbytes for a in _kept().values())
    # the second seed read the first one's arrays
    em = emu.ChannelEmulator(cfg, SCENE, share_echoes=True)
    assert em.echo_on_tones(5, 0, 0) is _kept()[(5, 0, 0)]


def test_scenarios_interleaved_each_keep_their_own_echoes(monkeypatch):
    """A multi-cell run alternates its cells' scenarios CPI by CPI (and threads of one worker may
    interleave runs): every entry is kept under the scenario that computed it, up to
    ECHO_SHARE_SCENARIOS scenarios, the least recently used dropped first."""
    cfgs = [run_config(ues=[dict(name="ue1", position_m=[55.0 + 5 * i, 0.0, 1.5])]) for i in range(3)]
    alone = [emu.ChannelEmulator(cfg, SCENE) for cfg in cfgs]
    shared = [emu.ChannelEmulator(cfg, SCENE, share_echoes=True) for cfg in cfgs]
    for c in range(3):
        for a, b in zip(alone, shared):  # interleaved: X computes, Y computes, X reads ...
            assert b.echo_on_tones(c, 0, 0).tobytes() == a.echo_on_tones(c, 0, 0).tobytes()
    for a, b in zip(alone, shared):
        assert b.echo_on_tones(1, 0, 0) is _kept(b._share_key)[(1, 0, 0)]
        assert b.echo_on_tones(1, 0, 0).tobytes() == a.echo_on_tones(1, 0, 0).tobytes()
    assert alone[0].echo_on_tones(1, 0, 0).tobytes() != alone[1].echo_on_tones(1, 0, 0).tobytes()
    monkeypatch.setattr(emu, "ECHO_SHARE_SCENARIOS", 2)
    fourth = emu.ChannelEmulator(run_config(ues=[dict(name="ue1", position_m=[75.0, 0.0, 1.5])]), SCENE,
                                 share_echoes=True)
    fourth.echo_on_tones(0, 0, 0)
    assert list(emu._SHARED.by_key) == [shared[2]._share_key, fourth._share_key]
    assert emu._SHARED.bytes == sum(a.nbytes for d in emu._SHARED.by_key.values() for a in d.values())
    # at the byte bound the older scenario makes room for the current one
    one = fourth.echo_on_tones(0, 0, 0).nbytes
    monkeypatch.setattr(emu, "ECHO_SHARE_BYTES", 4 * one)  # held: 3 of the third's, 1 of the fourth's
    for c in range(1, 4):
        fourth.echo_on_tones(c, 0, 0)
    assert list(emu._SHARED.by_key) == [fourth._share_key] and sorted(_kept()) == [(c, 0, 0) for c in range(4)]
    assert emu._SHARED.bytes == 4 * one


def test_the_share_is_bounded_and_speckle_is_never_shared(monkeypatch):
    cfg = run_config()
    em = emu.ChannelEmulator(cfg, SCENE, share_echoes=True)
    one = em.echo_on_tones(0, 0, 0).nbytes
    monkeypatch.setattr(emu, "ECHO_SHARE_BYTES", 2 * one)
    for c in range(1, 5):
        em.echo_on_tones(c, 0, 0)
    assert emu._SHARED.bytes == 2 * one and sorted(_kept()) == [(0, 0, 0), (1, 0, 0)]
    # past the bound the echo is still returned, computed
    assert np.array_equal(em.echo_on_tones(4, 0, 0), emu.ChannelEmulator(cfg, SCENE).echo_on_tones(4, 0, 0))
    emu._SHARED.clear()
    spk = run_config(impairments=dict(echo_diffuse_fraction=0.3))
    em = emu.ChannelEmulator(spk, SCENE, share_echoes=True)
    a, b = em.true_channel(2, seed=1)[0], em.true_channel(2, seed=2)[0]
    assert not emu._SHARED.by_key and not np.array_equal(a, b)
    # and the memory estimate counts none for it
    from isac_cli.campaign.checks import estimate_cost

    [term] = [t for t in estimate_cost(spk).terms if t.name.startswith("noise-free echoes")]
    assert term.bytes == 0 and [t for t in estimate_cost(cfg).terms if t.name.startswith("noise-free")][0].bytes > 0


def _run_through_share(cfgs) -> int:
    """Every echo of every configuration, in turn, through one process's share (each run on its
    channel slice, as the sensing stage builds it); the most bytes the share held at once."""
    held = 0
    for cfg in cfgs:
        em = emu.ChannelEmulator(cfg.scenario(), SCENE, share_echoes=True)
        for c in range(cfg.resolved_num_cpi):
            em.echo_on_tones(c, 0, 0)
            held = max(held, emu._SHARED.bytes)
    return held


def test_validate_counts_the_echoes_a_process_keeps_across_configurations():
    """``isac validate``'s per-process peak: the largest run's own arrays plus the echoes of the
    ECHO_SHARE_SCENARIOS largest distinct scenarios (a worker runs configurations in turn and keeps
    several), each scenario's as its run's estimate counts it; a configuration differing only in
    the tracker is the same scenario and counted once."""
    from isac_cli.campaign.checks import estimate_cost, process_peak_bytes

    def cfg(i, n, **over):
        return run_config(num_cpi=n, ues=[dict(name="ue1", position_m=[55.0 + 5 * i, 0.0, 1.5])], **over)

    sizes = (2, 5, 4, 3, 6)
    cfgs = [cfg(i, n) for i, n in enumerate(sizes)]
    twin = cfg(1, 5, tracker=dict(height_prior_m=15.0))  # same channel slice as cfgs[1]
    costs = [estimate_cost(c) for c in (*cfgs, twin)]
    own = max(sum(t.bytes for t in k.terms if not t.shared) for k in costs)
    kept_est = process_peak_bytes(zip((*cfgs, twin), costs)) - own
    # the four largest scenarios run last, one after another: the share holds exactly that
    assert _run_through_share([*cfgs, twin]) == kept_est
    # each scenario's echoes are what its run's estimate says
    emu._SHARED.clear()
    _run_through_share([cfgs[4]])
    assert emu._SHARED.bytes == sum(t.bytes for t in costs[4].terms if t.shared)
    # any other order holds no more
    for order in ((4, 1, 0, 2, 3), (0, 4, 1, 3, 2)):
        emu._SHARED.clear()
        assert _run_through_share([cfgs[i] for i in order]) <= kept_est
    # one scenario alone: its run's own estimate, which the twin does not double
    assert process_peak_bytes([(cfgs[1], costs[1]), (twin, costs[5])]) == costs[1].peak_bytes


def test_one_scenario_in_two_scenes_is_two_entries_of_the_share_and_of_the_estimate():
    """The share keys an echo by scenario and scene, so a campaign and its twin in another scene
    hold both; the validate estimate counts both (and one scene, passed or not, once)."""
    from isac_cli.campaign.checks import estimate_cost, process_peak_bytes

    cfg = run_config(num_cpi=3)
    other = Scene(name="flat2")
    cost = estimate_cost(cfg)
    echo = sum(t.bytes for t in cost.terms if t.shared)
    own = cost.peak_bytes - echo
    emu._SHARED.clear()
    for scene in (SCENE, other):
        em = emu.ChannelEmulator(cfg.scenario(), scene, share_echoes=True)
        for c in range(3):
            em.echo_on_tones(c, 0, 0)
    assert emu._SHARED.bytes == 2 * echo
    emu._SHARED.clear()
    assert process_peak_bytes([(cfg, cost, SCENE), (cfg, cost, other)]) == own + 2 * echo
    assert process_peak_bytes([(cfg, cost, SCENE), (cfg, cost, SCENE)]) == own + echo == process_peak_bytes([(cfg, cost)])
