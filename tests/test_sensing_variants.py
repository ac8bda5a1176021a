"""Variants of one channel: the executor emulates a channel once (up to the output stage) for
every run that differs only in output stage and sensing, and each run's artifacts are the bytes
it computes alone."""

import hashlib
import math
from pathlib import Path

import pytest

from conftest import ROOT
from isac_cli.campaign.executor import RunJob, batches, execute, plan, run_jobs
from isac_cli.campaign.manifest import load_campaign
from isac_cli.campaign.stages import (TIMING_ARTIFACTS, channel_key, compute_sensing, compute_sensing_variants,
                                      stage_keys)
from isac_cli.campaign.store import parquet_bytes

SMOKE = ROOT / "tests" / "data" / "smoke.yaml"
CELLS = ROOT / "tests" / "data" / "smoke_2cells.yaml"

VARIANTS = {  # sensing overrides only: one channel, four sensing nodes
    "os": {},
    "ca": {"sensing": {"cfar": {"kind": "ca"}}},
    "rank0": {"sensing": {"clutter_rank": 0, "export_candidates": 64}},
    "strict": {"sensing": {"keep_within_db": 3.0, "max_detections": 2, "export_margins": True}},
}


# the output stage behind one waveform channel (with a loaded link: the PUSCH peaks it sees), and
# a sensing variant behind two of them
STAGES = {
    "agc16": {},
    "agc8": {"channel": {"output_stage": {"bits": 8}}},
    "pinned": {"channel": {"output_stage": {"kind": "pinned", "gain_db": 150.0}}},
    "agc8_ca": {"channel": {"output_stage": {"bits": 8}}, "sensing": {"cfar": {"kind": "ca"}}},
    "none_rank0": {"channel": {"output_stage": {"kind": "none"}}, "sensing": {"clutter_rank": 0}},
}
LOADED = "channel: {fidelity: waveform, uplink: {offered_rate_mbps: 10.0}}\n"


def _manifest(tmp_path, base, extra: str = "", variants: dict = VARIANTS) -> Path:
    confs = "\n".join(f"  {n}: {o}" for n, o in variants.items())
    p = tmp_path / "variants.yaml"
    p.write_text(f"extends: {base}\ncampaign: variants\nseeds: [7, 8]\n{extra}configurations:\n{confs}\n")
    return p


def _bytes(tables: dict) -> dict:
    return {n: parquet_bytes(df) for n, df in tables.items() if n not in TIMING_ARTIFACTS}


@pytest.mark.parametrize("base,extra", [
    (SMOKE, "impairments: {cfo_hz: 1.5, cpi_drop_probability: 0.4}\n"),  # whole-CPI drops recorded per variant
    (CELLS, ""),  # two cells: one emulator per cell, shared by the variants
    (SMOKE, "channel: {fidelity: waveform}\n"),  # each variant demodulates its own copy of the grid
])
def test_each_variant_is_the_bytes_of_its_own_sensing_stage(tmp_path, base, extra):
    camp = load_campaign(_manifest(tmp_path, base, extra), allow_outside=True)
    cfgs = [camp.configs[n] for n in VARIANTS]
    assert cfgs[0].channel.fidelity == ("waveform" if "waveform" in extra else "estimate")
    assert len({channel_key(c, camp.scene, 7) for c in cfgs}) == 1
    assert len({stage_keys(c, camp.scene, 7)["sensing"] for c in cfgs}) == len(VARIANTS)
    together = compute_sensing_variants([(c.scenario(), c.sensing) for c in cfgs], camp.scene, 7)
    for cfg, got in zip(cfgs, together):
        alone = compute_sensing(cfg.scenario(), cfg.sensing, camp.scene, 7, {})
        assert _bytes(got) == _bytes(alone)
    # the variants do differ (the comparison is not of four copies)
    assert len({b"".join(v for _, v in sorted(_bytes(t).items())) for t in together}) == len(VARIANTS)
    if "cpi_drop" in extra:
        dropped = together[0]["cpi"].dropped
        assert 0 < dropped.sum() < len(dropped)
        assert all(t["cpi"].dropped.tolist() == dropped.tolist() for t in together)


def test_output_stage_variants_are_the_bytes_of_their_own_sensing_stage(tmp_path):
    camp = load_campaign(_manifest(tmp_path, SMOKE, LOADED, STAGES), allow_outside=True)
    cfgs = [camp.configs[n] for n in STAGES]
    assert len({channel_key(c, camp.scene, 7) for c in cfgs}) == 1
    assert len({c.channel.output_stage.model_dump_json() for c in cfgs}) == 4
    together = compute_sensing_variants([(c.scenario(), c.sensing) for c in cfgs], camp.scene, 7)
    for cfg, got in zip(cfgs, together):
        assert _bytes(got) == _bytes(compute_sensing(cfg.scenario(), cfg.sensing, camp.scene, 7, {}))
    gains = [float(t["cpi"].output_gain_db.iloc[-1]) for t in together]
    # the AGC scales to the word's full scale (2^(bits-1) - 1), pinned is its gain, none has none
    assert gains[1] == gains[3] and gains[0] - gains[1] == pytest.approx(20 * math.log10(32767 / 127), abs=1e-9)
    assert gains[2] == pytest.approx(150.0) and gains[4] == 0.0 and len({b"".join(v for _, v in sorted(_bytes(t).items())) for t in together}) == 5
    # a scenario that differs before the output stage is another channel
    other = cfgs[1].scenario().model_copy(update={"num_cpi": 2})
    with pytest.raises(ValueError, match="beyond channel.output_stage"):
        compute_sensing_variants([(cfgs[0].scenario(), cfgs[0].sensing), (other, cfgs[1].sensing)], camp.scene, 7)


def test_batches_fold_the_variants_of_a_channel_into_one_run(tmp_path):
    camp = load_campaign(_manifest(tmp_path, SMOKE), allow_outside=True)
    jobs = plan(camp, tmp_path / "out")
    first, rest = batches(jobs)
    assert len(first) == 2  # one run per seed emulates its channel ...
    assert all(len(j.sensing_siblings) == len(VARIANTS) - 1 for j in first)  # ... and senses every variant
    assert {j.seed for j in first} == {7, 8} and len(rest) == len(jobs) - 2
    # a variant of another seed is another channel: never folded
    assert all(channel_key(j.cfg, j.scene, j.seed) == channel_key(s.cfg, s.scene, s.seed)
               for j in first for s in rest if s.seed == j.seed)


def _artifacts(run_dir):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(run_dir.glob("*.parquet"))
            if p.stem not in TIMING_ARTIFACTS} | {"run.yaml": (run_dir / "run.yaml").read_bytes()}


@pytest.mark.parametrize("extra,variants", [("", VARIANTS), (LOADED, STAGES)])
def test_folded_runs_write_the_artifacts_of_runs_computed_alone(tmp_path, extra, variants):
    camp = load_campaign(_manifest(tmp_path, SMOKE, extra, variants), allow_outside=True)
    counts: dict = {}

    def tally(c):
        for k, v in c.items():
            counts[k] = [a + b for a, b in zip(counts.get(k, [0, 0]), v)]

    results = run_jobs(plan(camp, tmp_path / "folded"), num_jobs=1, on_nodes=tally)
    assert {s for _, s in results} == {"done"}
    assert counts["sensing"][0] == len(variants) * 2  # each sensing node computed once
    for j in plan(camp, tmp_path / "alone"):  # each run by itself, no siblings, its own cache
        solo = RunJob(j.campaign, j.configuration, j.seed, j.cfg, j.scene, tmp_path / "alone" / j.configuration)
        assert execute(solo) == "done"
        folded = RunJob(j.campaign, j.configuration, j.seed, j.cfg, j.scene, tmp_path / "folded")
        assert _artifacts(solo.run_dir) == _artifacts(folded.run_dir)
