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
    emu._SHARED.update(key=None, echo={}, bytes=0)
    yield
    emu._SHARED.update(key=None, echo={}, bytes=0)


def _front_bytes(em, seed, cpis=(0, 5, 9)):
    return b"".join(em.front(c, seed).estimates[0].tobytes() for c in cpis)


def test_shared_echoes_give_every_seed_the_bytes_it_computes_alone():
    cfg = run_config(impairments=dict(cfo_hz=1.5, cfo_random_phase=True, timing_cpi_sigma_s=5e-9))
    alone = {s: _front_bytes(emu.ChannelEmulator(cfg, SCENE), s) for s in (1, 2)}
    assert emu._SHARED["echo"] == {}  # not shared unless asked
    shared = {s: _front_bytes(emu.ChannelEmulator(cfg, SCENE, share_echoes=True), s) for s in (1, 2)}
    assert shared == alone and alone[1] != alone[2]
    assert len(emu._SHARED["echo"]) == 3
    he = next(iter(emu._SHARED["echo"].values()))
    assert he.dtype == emu.SRS_CHANNEL_DTYPE and not he.flags.writeable
    # the second seed read the first one's arrays
    em = emu.ChannelEmulator(cfg, SCENE, share_echoes=True)
    assert em.echo_on_tones(5, 0, 0) is emu._SHARED["echo"][(5, 0, 0)]


def test_another_scenario_drops_the_shared_echoes():
    a = emu.ChannelEmulator(run_config(), SCENE, share_echoes=True)
    a.front(0, 1)
    first = emu._SHARED["echo"][(0, 0, 0)]
    b = emu.ChannelEmulator(run_config(ues=[dict(name="ue1", position_m=[60.0, 0.0, 1.5])]), SCENE, share_echoes=True)
    got = b.echo_on_tones(0, 0, 0)
    assert list(emu._SHARED["echo"]) == [(0, 0, 0)] and got is not first
    assert not np.array_equal(got, first)  # the other UE's echo, not the stale one


def test_the_share_is_bounded_and_speckle_is_never_shared(monkeypatch):
    cfg = run_config()
    em = emu.ChannelEmulator(cfg, SCENE, share_echoes=True)
    one = em.echo_on_tones(0, 0, 0).nbytes
    monkeypatch.setattr(emu, "ECHO_SHARE_BYTES", 2 * one)
    for c in range(1, 5):
        em.echo_on_tones(c, 0, 0)
    assert emu._SHARED["bytes"] == 2 * one and sorted(emu._SHARED["echo"]) == [(0, 0, 0), (1, 0, 0)]
    # past the bound the echo is still returned, computed
    assert np.array_equal(em.echo_on_tones(4, 0, 0), emu.ChannelEmulator(cfg, SCENE).echo_on_tones(4, 0, 0))
    emu._SHARED.update(key=None, echo={}, bytes=0)
    spk = run_config(impairments=dict(echo_diffuse_fraction=0.3))
    em = emu.ChannelEmulator(spk, SCENE, share_echoes=True)
    a, b = em.true_channel(2, seed=1)[0], em.true_channel(2, seed=2)[0]
    assert emu._SHARED["echo"] == {} and not np.array_equal(a, b)
