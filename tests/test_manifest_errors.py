"""Broken manifests (issue 9, "Manifests"): each gives ONE line naming the file, the field path,
the value and the expectation, exit status 2, before anything is written, for `isac validate`
and `isac run` alike. Also: the real campaigns validate, the cost estimate and `--show`."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from isac_cli.campaign import checks
from isac_cli.campaign.checks import estimate_cost, format_bytes, format_seconds, memory_issue
from isac_cli.cli import app
from conftest import ROOT, run_config

runner = CliRunner()
SMOKE = ROOT / "tests" / "data" / "smoke.yaml"
FLAT = str(ROOT / "scenes" / "flat_los.yaml")
CANYON = str(ROOT / "scenes" / "street_canyon.yaml")
NAN, INF = float("nan"), float("inf")


def _smoke() -> dict:
    d = yaml.safe_load(SMOKE.read_text())
    d["scene"] = FLAT
    return d


def _write(tmp: Path, data: dict, name: str = "bad.yaml") -> Path:
    p = tmp / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def mutated(fn):
    """A case from a mutation of tests/data/smoke.yaml: returns (manifest, file named in the line)."""
    def build(tmp: Path):
        d = _smoke()
        fn(d)
        p = _write(tmp, d)
        return p, p
    return build


def raw(text: bytes | str, name: str = "bad.yaml"):
    def build(tmp: Path):
        p = tmp / name
        p.write_bytes(text if isinstance(text, bytes) else text.encode())
        return p, p
    return build


def _traj(d, **kw):
    d["targets"][0]["trajectory"].update(kw)


def _hover(d, **kw):
    d["targets"][0]["trajectory"] = {"kind": "hover", "centre_m": [27.0, 0.0, 55.0], "duration_s": 10.0, **kw}


def _sens(d, **kw):
    d.setdefault("sensing", {}).update(kw)


def _cfar(d, **kw):
    d.setdefault("sensing", {}).setdefault("cfar", {}).update(kw)


def _canyon(fn):
    def m(d):
        d["scene"] = CANYON
        fn(d)
    return m


def _two_ues(**second):
    def m(d):
        d["ues"] = [d["ues"][0], {"name": "ue2", "position_m": [-20.0, 55.0, 1.5], **second}]
    return m


def scene_with(text: str):
    """A manifest whose scene file (next to it) holds ``text``; the line names the manifest."""
    def build(tmp: Path):
        s = tmp / "scene.yaml"
        s.write_text(text)
        d = _smoke()
        d["scene"] = str(s)
        p = _write(tmp, d)
        return p, p
    return build


def scene_is_dir(tmp: Path):
    (tmp / "scenedir").mkdir()
    d = _smoke()
    d["scene"] = str(tmp / "scenedir")
    p = _write(tmp, d)
    return p, p


def manifest_is_dir(tmp: Path):
    p = tmp / "manifest.yaml"
    p.mkdir()
    return p, p


def extends_a_directory(tmp: Path):
    (tmp / "base.yaml").mkdir()
    d = _smoke()
    d["extends"] = "base.yaml"
    p = _write(tmp, d)
    return p, p


def manifest_is_fifo(tmp: Path):
    p = tmp / "manifest.yaml"
    os.mkfifo(p)  # exists, not a regular file (as /dev/null)
    return p, p


def extends_cycle(tmp: Path):
    (tmp / "a.yaml").write_text("extends: b.yaml\ncampaign: a\n")
    (tmp / "b.yaml").write_text("extends: a.yaml\ncampaign: b\n")
    return tmp / "a.yaml", tmp / "b.yaml"  # b's extends closes the cycle


def extends_self(tmp: Path):
    (tmp / "a.yaml").write_text("extends: a.yaml\ncampaign: a\n")
    return tmp / "a.yaml", tmp / "a.yaml"


def extends_missing(tmp: Path):
    (tmp / "c.yaml").write_text("extends: nowhere.yaml\ncampaign: c\n")
    return tmp / "c.yaml", tmp / "c.yaml"


def _dup_config_text() -> str:
    return (f"campaign: dup\nscene: {FLAT}\nseeds: [7]\nues:\n  - {{name: ue1, position_m: [55.0, 0.0, 1.5]}}\n"
            "num_cpi: 3\nconfigurations:\n  baseline: {}\n  baseline: {tracker: {sigma_range_m: 4.0}}\n")


def _dup_radio_text() -> str:
    return (f"campaign: dup\nscene: {FLAT}\nseeds: [7]\nradio:\n  carrier_hz: 3.5e+9\n  carrier_hz: 3.6e+9\n"
            "ues:\n  - {name: ue1, position_m: [55.0, 0.0, 1.5]}\nnum_cpi: 3\nconfigurations: {baseline: {}}\n")


def _laughs() -> str:
    """A "billion laughs" document: nine levels of ten aliases each expand to 10^9 strings."""
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    return "\n".join(lines) + "\ncampaign: x\n"


def extends_chain(tmp: Path):
    """A chain of 40 manifests, each extending the next."""
    for i in range(40):
        (tmp / f"m{i}.yaml").write_text(f"extends: m{i + 1}.yaml\ncampaign: c{i}\n")
    d = _smoke()
    _write(tmp, d, "m40.yaml")
    return tmp / "m0.yaml", tmp / "m16.yaml"  # the line names the manifest whose extends: passes the limit


def _outside_base(tmp: Path) -> Path:
    """A valid base manifest outside both the manifest's folder and the project tree."""
    elsewhere = tmp.parent / f"{tmp.name}-elsewhere"
    elsewhere.mkdir(exist_ok=True)
    return _write(elsewhere, _smoke(), "base.yaml")


def extends_outside(tmp: Path):
    base = _outside_base(tmp)
    p = tmp / "bad.yaml"
    p.write_text(f"extends: {base}\ncampaign: out\n")
    return p, p


def huge_file(tmp: Path):
    p = tmp / "bad.yaml"
    p.write_text("campaign: x\nnotes: {pad: '" + "x" * (2 << 20) + "'}\n")
    return p, p


SLOW = 82.0 / (1e6 * 0.64)  # m/s: the smoke transit (82 m) lasts 10^6 CPIs of 0.64 s

CASES = {
    # -- NaN / inf in floats (the Strict base) -------------------------------------------
    "carrier-nan": (mutated(lambda d: d.update(radio={"carrier_hz": NAN})), "radio.carrier_hz"),
    "carrier-inf": (mutated(lambda d: d.update(radio={"carrier_hz": INF})), "radio.carrier_hz"),
    "ue-position-inf": (mutated(lambda d: d["ues"][0].update(position_m=[INF, 0.0, 1.5])), "ues.0.position_m"),
    "cfo-nan": (mutated(lambda d: d.update(impairments={"cfo_hz": NAN})), "impairments.cfo_hz"),
    "rcs-nan": (mutated(lambda d: d["targets"][0]["rcs"].update(rcs_dbsm=NAN)), "targets.0.rcs.rcs_dbsm"),
    "height-prior-nan": (mutated(lambda d: d.update(tracker={"height_prior_m": NAN})), "tracker.height_prior_m"),
    "height-prior-inf": (mutated(lambda d: d.update(tracker={"height_prior_m": -INF})), "tracker.height_prior_m"),
    "transit-start-nan": (mutated(lambda d: _traj(d, start_m=[NAN, 0.0, 55.0])), "targets.0.trajectory.start_m"),
    "speed-inf": (mutated(lambda d: _traj(d, speed_mps=INF)), "targets.0.trajectory.speed_mps"),
    "cfar-offset-nan": (mutated(lambda d: _cfar(d, offset_db=NAN)), "sensing.cfar.offset_db"),
    "scene-ground-nan": (scene_with("name: s\nground: {z_m: .nan}\n"), "ground.z_m"),
    # -- duplicates ----------------------------------------------------------------------
    "duplicate-seeds": (mutated(lambda d: d.update(seeds=[7, 8, 7])), "seeds.2"),
    "duplicate-configuration-key": (raw(_dup_config_text()), "configurations.baseline"),
    "duplicate-radio-key": (raw(_dup_radio_text()), "radio.carrier_hz"),
    "duplicate-ue-names": (mutated(_two_ues(name="ue1", comb_offset=1)), "ues.1.name"),
    "duplicate-target-names": (mutated(lambda d: d.update(targets=[d["targets"][0]] * 2)), "targets.1.name"),
    # -- geometry ------------------------------------------------------------------------
    "ue-inside-building": (mutated(_canyon(lambda d: d["ues"][0].update(position_m=[40.0, 20.0, 1.5]))),
                           "ues.0.position_m"),
    "gnb-inside-building": (mutated(_canyon(lambda d: d.update(gnb={"position_m": [0.0, 20.0, 10.0]}))),
                            "gnb.position_m"),
    "ue-below-ground": (mutated(lambda d: d["ues"][0].update(position_m=[55.0, 0.0, -1.0])), "ues.0.position_m"),
    "target-below-ground": (mutated(lambda d: _traj(d, start_m=[27.0, -40.0, -5.0])), "targets.0.trajectory.start_m"),
    "hover-below-ground": (mutated(lambda d: _hover(d, centre_m=[27.0, 0.0, -3.0])), "targets.0.trajectory.centre_m"),
    "transit-through-gnb": (mutated(lambda d: _traj(d, start_m=[-75.0, -40.0, 10.0], end_m=[-75.0, 40.0, 10.0])),
                            "targets.0.trajectory"),
    "transit-through-ue": (mutated(lambda d: _traj(d, start_m=[55.0, -40.0, 1.5], end_m=[55.0, 40.0, 1.5])),
                           "targets.0.trajectory"),
    "hover-at-gnb": (mutated(lambda d: _hover(d, centre_m=[-75.0, 0.0, 10.3])), "targets.0.trajectory.centre_m"),
    "transit-through-building": (mutated(_canyon(lambda d: _traj(d, start_m=[0.0, -40.0, 30.0],
                                                                 end_m=[0.0, 42.0, 30.0]))), "targets.0.trajectory"),
    "gnb-at-ue": (mutated(lambda d: d["ues"][0].update(position_m=[-75.0, 0.0, 10.0])), "ues.0.position_m"),
    # -- names that would escape --out ---------------------------------------------------
    "campaign-dotdot": (mutated(lambda d: d.update(campaign="..")), "campaign"),
    "campaign-dot": (mutated(lambda d: d.update(campaign=".")), "campaign"),
    "campaign-hidden": (mutated(lambda d: d.update(campaign=".hidden")), "campaign"),
    "campaign-slash": (mutated(lambda d: d.update(campaign="a/../../b")), "campaign"),
    "configuration-dotdot": (mutated(lambda d: d.update(configurations={"..": {}})), "configurations"),
    "configuration-dot": (mutated(lambda d: d.update(configurations={".": {}})), "configurations"),
    # -- tracebacks before: unreadable files ---------------------------------------------
    "scene-invalid-yaml": (scene_with("name: s\nbuildings: [\n"), "line 3, column 1"),
    "scene-is-directory": (scene_is_dir, "scene"),
    "manifest-not-utf8": (raw(b"campaign: \xe9t\xe9\nscene: x\n"), "(file): got bytes that are not UTF-8"),
    "manifest-binary": (raw(b"\x00\x01\x02\x03binary\x00"), "(file): got binary data"),
    "manifest-invalid-yaml": (raw("campaign: x\n  bad: [\n"), "line 2, column"),
    "manifest-is-directory": (manifest_is_dir, "(file): got a directory"),
    "manifest-is-fifo": (manifest_is_fifo, "(file): got not a regular file"),
    "extends-a-directory": (extends_a_directory, "extends: got 'base.yaml'; expected: a manifest file (that is a directory)"),
    "manifest-empty": (raw(""), "(top level)"),
    "manifest-a-list": (raw("- a\n- b\n"), "(top level)"),
    # -- tracebacks or exhausted memory in run -------------------------------------------
    "zero-length-transit": (mutated(lambda d: _traj(d, end_m=[27.0, -40.0, 55.0])), "targets.0.trajectory"),
    "instant-transit": (mutated(lambda d: _traj(d, speed_mps=1e300)), "targets.0.trajectory"),
    "no-cpi-without-num-cpi": (mutated(lambda d: (d.pop("num_cpi"), _traj(d, speed_mps=500.0))),
                               "targets.0.trajectory"),
    "no-targets-no-num-cpi": (mutated(lambda d: (d.pop("num_cpi"), d.pop("targets"))), "num_cpi"),
    "unknown-range-window": (mutated(lambda d: _sens(d, range_window="bogus")), "sensing.range_window"),
    "unknown-doppler-window": (mutated(lambda d: _sens(d, doppler_window="hanning-ish")), "sensing.doppler_window"),
    "window-needs-parameter": (mutated(lambda d: _sens(d, doppler_window="kaiser")), "sensing.doppler_window"),
    "negative-guard-cells": (mutated(lambda d: _cfar(d, guard_cells=[-1, 5])), "sensing.cfar.guard_cells"),
    "training-inside-guard": (mutated(lambda d: _cfar(d, training_cells=[10, 8])), "sensing.cfar.guard_cells"),
    "cfar-window-wider-than-map": (mutated(lambda d: _cfar(d, training_cells=[28, 80])),
                                   "sensing.cfar.training_cells"),
    "seed-negative": (mutated(lambda d: d.update(seeds=[-1])), "seeds.0"),
    "seed-too-large": (mutated(lambda d: d.update(seeds=[2**32])), "seeds.0"),
    "hover-seed-negative": (mutated(lambda d: _hover(d, seed=-1)), "targets.0.trajectory.seed"),
    "range-bins-2^34": (mutated(lambda d: _sens(d, num_range_bins=2**34)), "sensing.num_range_bins"),
    "doppler-bins-2^31": (mutated(lambda d: _sens(d, num_doppler_bins=2**31)), "sensing.num_doppler_bins"),
    "occasions-2^31": (mutated(lambda d: (d.update(srs={"num_occasions": 2**31}), _sens(d, num_doppler_bins=2**31))),
                       "srs.num_occasions"),
    "num-cpi-10^13": (mutated(lambda d: d.update(num_cpi=10**13)), "num_cpi"),
    "hover-for-30000-years": (mutated(lambda d: (d.pop("num_cpi"), _hover(d, duration_s=1e12))),
                              "targets.0.trajectory.duration_s"),
    "range-bins-below-tones": (mutated(lambda d: _sens(d, num_range_bins=512)), "sensing.num_range_bins"),
    "range-gate-beyond-unambiguous": (mutated(lambda d: _sens(d, range_gate_m=[0.0, 6000.0])),
                                      "sensing.range_gate_m"),
    "waveform-two-ports": (mutated(lambda d: (d.update(channel={"fidelity": "waveform"}),
                                              d["ues"][0].update(num_tx_ports=2))), "ues.0.num_tx_ports"),
    "tones-exceed-band": (mutated(lambda d: d.update(srs={"num_tones": 700})), "srs.num_tones"),
    "confirm-m-above-n": (mutated(lambda d: d.update(tracker={"confirm_m": 3, "confirm_n": 2})), "tracker.confirm_m"),
    "snapshot-cpi-out-of-run": (mutated(lambda d: _sens(d, rd_snapshot_cpis=[5])), "sensing.rd_snapshot_cpis.0"),
    # -- imprecise before ----------------------------------------------------------------
    "pair-gates-count": (mutated(lambda d: _sens(d, pair_range_gates_m=[[0.0, 60.0], [0.0, 85.0]])),
                         "sensing.pair_range_gates_m: got [[0, 60], [0, 85]]; expected: one (min, max) gate per bistatic pair: 1"),
    "pair-gate-outside-envelope": (mutated(lambda d: _sens(d, pair_range_gates_m=[[0.0, 120.0]])),
                                   "sensing.pair_range_gates_m: got [[0.0, 120.0]]; expected: gate 0 (0.0, 120.0): "
                                   "each a (min, max) inside range_gate_m (0.0, 85.0)"),
    "profile-twin-twice": (mutated(lambda d: d.update(profile_twins=["testbed", "testbed"])),
                           "profile_twins.1: got 'testbed'; expected: each profile once"),
    "required-field-missing": (mutated(lambda d: d.pop("scene")),
                               "scene: missing; expected: a value (the field is required)"),
    "range-gate-reversed": (mutated(lambda d: _sens(d, range_gate_m=[85.0, 0.0])),
                            "sensing.range_gate_m: got [85.0, 0.0]; expected: (min, max) with 0 <= min < max <= 10 km"),
    "doppler-gate-reversed": (mutated(lambda d: _sens(d, doppler_gate_mps=[2.0, 1.0])),
                              "sensing.doppler_gate_mps: got [2.0, 1.0]; expected: (min, max) magnitudes"),
    "array-too-large-for-memory": (mutated(lambda d: d.update(gnb={"array": {"kind": "ula", "num_rows": 1,
                                                                             "num_cols": 100000}})),
                                   "gnb.array.num_cols: got 100000; expected: a run that fits in memory"),
    "comb-offset-collision": (mutated(_two_ues(comb_offset=0)), "ues.1.comb_offset: got 0"),
    "comb-offset-above-comb": (mutated(lambda d: d["ues"][0].update(comb_offset=2)), "ues.0.comb_offset: got 2"),
    "ula-with-two-rows": (mutated(lambda d: d.update(gnb={"array": {"kind": "ula", "num_rows": 2}})),
                          "gnb.array.num_rows"),
    "explicit-rcs-missing": (mutated(lambda d: d["targets"][0].update(rcs={"kind": "explicit"})),
                             "targets.0.rcs.rcs_dbsm"),
    "phase-offsets-length": (mutated(lambda d: d.update(impairments={"rx_phase_offsets_deg": [0.0, 1.0]})),
                             "impairments.rx_phase_offsets_deg"),
    "override-bad-window": (mutated(lambda d: d["configurations"].update(abl={"sensing": {"doppler_window": "x"}})),
                            "configurations.abl.sensing.doppler_window"),
    # -- resource guards (a hang, a RecursionError or a TypeError before) ------------------------
    "yaml-alias-bomb": (raw(_laughs()), "more than 200000 nodes once its aliases are expanded"),
    "yaml-deep-nesting": (raw("campaign: " + "[" * 5000 + "]" * 5000 + "\n"), "(file): got nesting deeper"),
    "yaml-nesting-over-limit": (raw("campaign: " + "[" * 80 + "]" * 80 + "\n"), "levels of nesting"),
    "yaml-list-as-key": (raw("? [1, 2]\n: x\ncampaign: x\n"), "a mapping key must be a scalar"),
    "extends-chain-too-long": (extends_chain, "chain of more than 16 manifests"),
    "extends-outside-the-trees": (extends_outside, "(pass --allow-outside to read files elsewhere)"),
    "file-over-1-mib": (huge_file, "expected: a YAML manifest of at most 1048576 bytes"),
    "seeds-over-10^4": (mutated(lambda d: d.update(seeds=list(range(10_001)))), "seeds: got [0, 1, 2"),
    # -- silently wrong before (issue 19): aliasing, a run longer than the flight, leaving the scene --
    "target-faster-than-nyquist": (mutated(lambda d: _traj(d, speed_mps=40.0)),
                                   "targets.0.trajectory: got a 2.05 s transit (82 m at 40 m/s); expected: a bistatic "
                                   "range rate within the unambiguous"),
    "num-cpi-beyond-trajectory": (mutated(lambda d: d.update(num_cpi=100)), "num_cpi: got 100; expected: at most 64 CPIs"),
    "ue-outside-scene": (mutated(lambda d: d["ues"][0].update(position_m=[150.0, 0.0, 1.5])),
                         "ues.0.position_m: got [150, 0, 1.5]; expected: a UE inside the scene's boundary"),
    "hover-walks-out-of-scene": (mutated(lambda d: (d.pop("num_cpi"), _hover(d, centre_m=[95.0, 0.0, 55.0],
                                                                             sigma_v_mps=0.5, tau_s=30.0,
                                                                             duration_s=200.0, seed=0))),
                                 "targets.0.trajectory: got a 200 s hover; expected: a target inside the scene's"),
    # -- validated, then crashed in run before (issue 19) ----------------------------------
    "rcs-1e6-dbsm": (mutated(lambda d: d["targets"][0]["rcs"].update(rcs_dbsm=1e6)),
                     "targets.0.rcs.rcs_dbsm: got 1e+06; expected: an RCS within -100..100 dBsm"),
    "sphere-of-1e200-m": (mutated(lambda d: d["targets"][0].update(rcs={"kind": "sphere", "radius_m": 1e200})),
                          "targets.0.rcs.radius_m: got 1e+200; expected: an RCS within -100..100 dBsm (this sphere"),
    "carrier-10-mhz": (mutated(lambda d: d.update(radio={"carrier_hz": 1e7})),
                       "radio.carrier_hz: got 1e+07; expected: a carrier and SRS period whose unambiguous range rate"),
    "srs-period-20-us": (mutated(lambda d: d.update(srs={"period_s": 2e-5})),
                         "srs.period_s: got 2e-05; expected: a carrier and SRS period"),
    "tdd-without-uplink": (mutated(lambda d: d.update(channel={"uplink": {"tdd_pattern": "DDDDDDDDDD"}})),
                           "channel.uplink.tdd_pattern: got 'DDDDDDDDDD'; expected: a pattern with at least one uplink"),
    "srs-slot-downlink": (mutated(lambda d: d.update(channel={"uplink": {"srs_slot": 0}})),
                          "channel.uplink.srs_slot: got 0; expected: an uplink slot of the SRS period"),
    "max-prb-1000": (mutated(lambda d: d.update(channel={"uplink": {"max_prb": 1000}})),
                     "channel.uplink.max_prb: got 1000; expected: at most the carrier's radio.num_prb = 106 PRB"),
    "min-grant-above-max": (mutated(lambda d: d.update(channel={"uplink": {"max_prb": 4, "min_grant_prb": 5}})),
                            "channel.uplink.min_grant_prb: got 5; expected: at most channel.uplink.max_prb = 4"),
    # -- waypoint and random paths (issue 21) ------------------------------------------------
    "waypoint-zero-length-leg": (mutated(lambda d: d["targets"][0].update(trajectory={
        "kind": "waypoints", "points_m": [[27, -40, 55], [27, -40, 55], [27, 0, 55]], "speed_mps": 2.0})),
        "targets.0.trajectory.points_m.1: got [27.0, -40.0, 55.0]; expected: a point other than points_m.0"),
    "random-faster-than-nyquist": (mutated(lambda d: d["targets"][0].update(trajectory={
        "kind": "random", "duration_s": 20.0, "area_m": [[-30, 30], [-30, 30]], "speed_mps": [2.0, 15.0]})),
        "targets.0.trajectory.speed_mps: got [2, 15]; expected: speeds up to"),
    "random-duration-infeasible": (mutated(lambda d: d["targets"][0].update(trajectory={
        "kind": "random", "duration_s": 1000.0, "area_m": [[0, 20], [0, 20]], "altitude_m": [50, 60]})),
        "targets.0.trajectory.duration_s: got 1000.0; expected: a duration a path of 2 leg(s)"),
    "random-below-ground": (mutated(lambda d: d["targets"][0].update(trajectory={
        "kind": "random", "duration_s": 20.0, "area_m": [[-30, 30], [-30, 30]], "altitude_m": [-5, 50]})),
        "targets.0.trajectory.altitude_m: got [-5, 50]; expected: altitudes above the ground"),
    "random-no-admissible-draw": (mutated(lambda d: d["targets"][0].update(trajectory={
        "kind": "random", "duration_s": 20.0, "area_m": [[-30, 30], [-30, 30]], "speed_mps": [1.0, 1.0001]})),
        "targets.0.trajectory: got a 20 s random path (seed 0, 2 legs); expected: random path (seed 0): no draw in "
        "10000"),
    # -- extends -------------------------------------------------------------------------
    "extends-cycle": (extends_cycle, "extends"),
    "extends-self": (extends_self, "extends"),
    "extends-missing-base": (extends_missing, "extends"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_broken_manifest_is_one_line_exit_2_nothing_written(tmp_path, case):
    build, field = CASES[case]
    manifest, named = build(tmp_path)
    out = tmp_path / "out"
    for cmd in (["validate", str(manifest)], ["run", str(manifest), "--out", str(out), "--jobs", "1"]):
        res = runner.invoke(app, cmd)
        text = res.output
        lines = [ln for ln in text.splitlines() if ln.strip()]
        assert res.exit_code == 2, (cmd[0], text, res.exception)
        assert "Traceback" not in text and not isinstance(res.exception, (MemoryError, ValueError, TypeError))
        assert len(lines) == 1, text
        assert lines[0].startswith("error: ") and str(named) in lines[0], text
        assert field in lines[0], text
    assert not out.exists() or not any(out.rglob("*"))


def test_override_inherits_base_attribution(tmp_path):
    """A problem of the top-level values is reported at the top-level field, not under a configuration."""
    d = _smoke()
    d["sensing"] = {"range_window": "bogus"}
    d["configurations"] = {"a": {"tracker": {"sigma_range_m": 4.0}}}
    res = runner.invoke(app, ["validate", str(_write(tmp_path, d))])
    assert res.exit_code == 2 and ": sensing.range_window: got 'bogus'" in res.output


def test_real_campaigns_validate_with_estimates():
    files = sorted((ROOT / "campaigns").glob("*.yaml")) + sorted((ROOT / "tests" / "data").glob("*.yaml"))
    res = runner.invoke(app, ["validate", *map(str, files)])
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert sum(ln.startswith("ok: ") for ln in lines) == len(files)
    assert any(ln.strip().startswith("estimate baseline: 64 CPIs x 1 pair, map 4 x 126 x 128 complex64")
               for ln in lines), res.stdout
    assert sum("estimate total:" in ln for ln in lines) == len(files)
    # one `isac run` of all of them shares its workers: one line for the lot, no smaller a peak
    [last] = [ln for ln in lines if ln.startswith("estimate over the ")]
    assert last == lines[-1] and last.startswith(f"estimate over the {len(files)} files: ")

    def mib(ln):
        v, u = re.search(r"peak ~([0-9.]+) (KiB|MiB|GiB)", ln).groups()
        return float(v) * {"KiB": 2**-10, "MiB": 1, "GiB": 2**10}[u]

    assert mib(last) >= max(mib(ln) for ln in lines if "estimate total:" in ln)
    one = runner.invoke(app, ["validate", str(files[0])])
    assert one.exit_code == 0 and "estimate over" not in one.stdout


def test_feasible_but_long_manifest_validates_with_an_hours_estimate(tmp_path, monkeypatch):
    monkeypatch.setattr(checks, "machine_memory_bytes", lambda: 64 * 2**30)
    d = _smoke()
    d.pop("num_cpi")
    _traj(d, speed_mps=SLOW)
    p = _write(tmp_path, d, "long.yaml")
    res = runner.invoke(app, ["validate", str(p)])
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert lines[0].startswith(f"ok: {p}")
    est = [ln for ln in lines if "estimate baseline:" in ln]
    assert len(est) == 1 and "1000000 CPIs x 1 pair" in est[0] and " h per run" in est[0], res.stdout


def test_show_prints_the_resolved_manifest():
    res = runner.invoke(app, ["validate", "--show", str(ROOT / "campaigns" / "nlos.yaml")])
    assert res.exit_code == 0, res.output
    shown = yaml.safe_load(res.stdout)
    flat = yaml.safe_load((ROOT / "campaigns" / "flat_los.yaml").read_text())
    assert shown["campaign"] == "nlos" and shown["scene"].endswith("street_canyon.yaml")
    assert shown["sensing"] == flat["sensing"] and shown["tracker"] == flat["tracker"]
    assert list(shown["configurations"]) == ["baseline", "testbed", "testbed_jitter"]
    assert res.stdout.startswith("# ok: ")


# -- the estimator's arithmetic -------------------------------------------------------------

def test_estimate_cost_arithmetic_at_the_default_sizes():
    cfg = run_config()  # flat_los geometry: 82 m at 2 m/s = 64 CPIs; 4 rx ports, 64 x 624, 4096 x 128
    c = estimate_cost(cfg)
    ports, occ, tones, nr, nd = 4, 64, 624, 4096, 128
    rows = math.floor(85.0 / cfg.numerology().range_bin_m) + 1  # 70 bins in the 0..85 m gate
    g = rows + 2 * 28  # + the CFAR training margin
    assert (c.num_cpi, c.num_pairs, c.map_shape) == (64, 1, (ports, g, nd)) and g == 126
    assert c.map_bytes == ports * g * nd * 8
    want = {
        "channel estimates": ports * occ * tones * 8,
        "channel synthesis": ports * occ * tones * 8 * 3,
        "noise-free echoes": 64 * ports * occ * tones * 8,  # every CPI's echo, under ECHO_SHARE_BYTES
        "sensing working copies": ports * occ * tones * 8 * 3,
        "range IDFT": ports * occ * nr * 8 * 2,
        "range-Doppler map": ports * g * (2 * nd + occ) * 8,
        "power maps": g * nd * 4 * 4,
        "per-CPI tables": 64 * (2048 + 1024),
        "interpreter": 300 * 2**20,
    }
    got = {t.name: t.bytes for t in c.terms}
    assert len(got) == len(want)
    for prefix, b in want.items():
        [name] = [n for n in got if n.startswith(prefix)]
        assert got[name] == b, name
    assert c.peak_bytes == sum(want.values())
    per_cpi_ms = (checks.MS_PER_CPI_TRACKER + checks.MS_PER_H_ELEMENT * ports * occ * tones
                  + checks.MS_PER_IDFT_ELEMENT * ports * occ * nr + checks.MS_PER_MAP_CELL * ports * g * nd)
    assert c.seconds == pytest.approx(64 * per_cpi_ms / 1e3)
    assert 1.0 < c.seconds < 2.5  # ~25 ms per CPI measured
    assert c.largest().name.startswith("interpreter")


def test_estimate_cost_full_map_waveform_and_drivers():
    cfg = run_config(sensing={"gated_map": False}, channel={"fidelity": "waveform"}, num_cpi=10)
    c = estimate_cost(cfg)
    num = cfg.numerology()
    assert c.map_shape == (4, 4096, 128) and c.num_cpi == 10
    wave = [t for t in c.terms if t.name.startswith("waveform OFDM")]
    assert len(wave) == 1 and wave[0].bytes == 4 * 64 * (num.fft_size + num.cp_length) * 16 * 6
    assert num.fft_size + num.cp_length == 1536 + 108
    big = estimate_cost(run_config(sensing={"num_range_bins": 2**24}))
    assert big.largest().name.startswith("range IDFT") and big.largest().driver() == ("sensing.num_range_bins", 2**24)
    issue = memory_issue(big, 2**30, 2**31)
    assert issue.field == "sensing.num_range_bins" and issue.value == str(2**24)
    assert "have 1 GiB usable of 2 GiB" in issue.expected and "needs ~" in issue.expected
    assert memory_issue(big, 2**50) is None


def test_format_helpers():
    assert format_bytes(512) == "512 B" and format_bytes(1536) == "1.5 KiB" and format_bytes(5 * 2**40) == "5 TiB"
    assert format_seconds(0.076) == "76 ms" and format_seconds(90) == "1.5 min" and format_seconds(7200) == "2 h"


def test_every_listed_window_name_is_one_scipy_builds_from_the_name_alone():
    import numpy as np
    from scipy.signal import get_window

    from isac_cli.campaign.checks import WINDOW_NAMES

    for name in sorted(WINDOW_NAMES):
        w = get_window(name, 16, fftbins=False)
        assert w.shape == (16,) and np.all(np.isfinite(w)), name


def test_yaml_merge_keys_are_the_document_they_expand_to(tmp_path):
    """`<<: *base` (legal YAML, as yaml.safe_load reads it): the manifest validates and resolves to
    what the written-out configurations give; explicit keys beside the merge win."""
    from isac_cli.campaign.manifest import load_campaign

    head = f"campaign: merge\nscene: {FLAT}\nseeds: [7]\nues:\n  - {{name: ue1, position_m: [55.0, 0.0, 1.5]}}\nnum_cpi: 3\n"
    (tmp_path / "merged.yaml").write_text(
        head + "configurations:\n  a: &base {sensing: {clutter_rank: 2}, tracker: {sigma_range_m: 5.0}}\n"
        "  b: {<<: *base, tracker: {sigma_range_m: 6.0}}\n")
    (tmp_path / "written.yaml").write_text(
        head + "configurations:\n  a: {sensing: {clutter_rank: 2}, tracker: {sigma_range_m: 5.0}}\n"
        "  b: {sensing: {clutter_rank: 2}, tracker: {sigma_range_m: 6.0}}\n")
    assert runner.invoke(app, ["validate", str(tmp_path / "merged.yaml")]).exit_code == 0
    m, w = load_campaign(tmp_path / "merged.yaml"), load_campaign(tmp_path / "written.yaml")
    assert m.configs == w.configs
    assert m.configs["b"].sensing.clutter_rank == 2 and m.configs["b"].tracker.sigma_range_m == 6.0


def test_allow_outside_reads_a_base_elsewhere(tmp_path):
    base = _outside_base(tmp_path)
    p = tmp_path / "m.yaml"
    p.write_text(f"extends: {base}\ncampaign: out\n")
    assert runner.invoke(app, ["validate", str(p)]).exit_code == 2
    res = runner.invoke(app, ["validate", "--allow-outside", str(p)])
    assert res.exit_code == 0 and res.output.startswith(f"ok: {p}: campaign out"), res.output


@pytest.mark.parametrize("top, base_edit, needle", [
    # a bad value of the base: its file named, and the manifest read
    ("extends: base.yaml\ncampaign: top\n", {"num_cpi": -3}, "{base}: num_cpi: got -3; expected: Input should be "
     "greater than 0 (extended by {top})"),
    # a base's configuration, inherited whole
    ("extends: base.yaml\ncampaign: top\n", {"configurations": {"bad": {"sensing": {"range_gate_m": [9.0, 1.0]}}}},
     "{base}: configurations.bad.sensing.range_gate_m: got [9.0, 1.0]"),
    # the top file's own override: the top file, as before
    ("extends: base.yaml\ncampaign: top\nconfigurations: {x: {tracker: {confirm_m: -1}}}\n", {},
     "{top}: configurations.x.tracker.confirm_m: got -1"),
    # overridden in the top file: the top file's value is the one at fault
    ("extends: base.yaml\ncampaign: top\nnum_cpi: -4\n", {"num_cpi": -3}, "{top}: num_cpi: got -4"),
])
def test_an_error_names_the_file_of_the_extends_chain_that_states_the_value(tmp_path, top, base_edit, needle):
    d = _smoke()
    d.update(base_edit)
    base = _write(tmp_path, d, "base.yaml")
    t = tmp_path / "top.yaml"
    t.write_text(top)
    res = runner.invoke(app, ["validate", str(t)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.strip().splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output
    assert needle.format(base=base, top=t) in lines[0], res.output
