"""Bad input a review found handled wrongly: each is now one line and exit 2 (or, for the file
mode, what an ordinary open() gives), and each case fails on the code before the mend."""

import os
import stat
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from isac_cli.cli import app

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "tests" / "data" / "smoke.yaml"
runner = CliRunner()


def _manifest(tmp: Path, **over) -> Path:
    d = yaml.safe_load(SMOKE.read_text())
    d["scene"] = str(ROOT / "scenes" / "flat_los.yaml")
    d.update(over)
    p = tmp / "m.yaml"
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    return p


def _one_line_exit_2(res):
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output and (res.exception is None or isinstance(res.exception, SystemExit))


def test_negative_jobs_is_a_usage_error_not_a_traceback(tmp_path):
    m = _manifest(tmp_path)
    for argv in (["--jobs", "-1"], ["-j", "-100"], ["--jobs", "-1", "--scheduler", "local"]):
        res = runner.invoke(app, ["run", str(m), "--out", str(tmp_path / "out"), *argv])
        _one_line_exit_2(res)
        assert "--jobs" in res.output and not (tmp_path / "out").exists()


@pytest.mark.parametrize("pace", ["nan", "inf", "-inf", "1e308", "-1"])
def test_live_pace_must_be_a_finite_period(pace):
    from isac_cli.live.supervisor import MAX_PACE_S, LiveError, check_options

    with pytest.raises(LiveError, match=r"--pace .*in \[0, 3600\]"):
        check_options("e2", pace, "plain", "sqlite")
    for ok in ("radio", "max", "0", "0.64", str(MAX_PACE_S)):
        check_options("e2", ok, "plain", "sqlite")


@pytest.mark.parametrize("url", ["redis://h:99999/0", "redis://h:0/0", "redis://h:x/0", "redis://h/abc",
                                 "redis://:6379/0", "sqlite:///", "redis://h/-1"])
def test_a_malformed_store_url_is_refused_before_anything_starts(url):
    from isac_cli.live.store import StoreError, check_url

    with pytest.raises(StoreError, match="--store"):
        check_url(url)


@pytest.mark.parametrize("url", ["sqlite", "sqlite:///tmp/x.db", "redis://h", "redis://h:6379", "redis://h:6379/15"])
def test_well_formed_store_urls_pass(url):
    from isac_cli.live.store import check_url

    check_url(url)


def test_an_unreachable_c2_sink_is_named():
    import socket

    from isac_cli.config.c2 import C2Config
    from isac_cli.live.c2 import open_sinks

    with socket.socket() as s:  # a port nobody listens on: bound, never listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        with pytest.raises(ConnectionError, match=rf"--c2 sapient://127.0.0.1:{port}: cannot connect"):
            open_sinks([f"sapient://127.0.0.1:{port}"], C2Config())


def test_artifacts_get_the_mode_an_ordinary_open_gives(tmp_path):
    from isac_cli.campaign.store import write_bytes, write_parquet, write_text

    import pandas as pd

    old = os.umask(0o022)
    try:
        write_bytes(b"x", tmp_path / "a.bin")
        write_text("x", tmp_path / "b.txt")
        write_parquet(pd.DataFrame({"a": [1]}), tmp_path / "c.parquet")
        os.umask(0o077)
        write_text("x", tmp_path / "d.txt")
    finally:
        os.umask(old)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in tmp_path.iterdir()}
    assert modes == {"a.bin": 0o644, "b.txt": 0o644, "c.parquet": 0o644, "d.txt": 0o600}


def test_aggregate_of_an_empty_runs_folder_is_refused(tmp_path):
    (tmp_path / "runs").mkdir()
    res = runner.invoke(app, ["aggregate", "--out", str(tmp_path)])
    _one_line_exit_2(res)
    assert "no runs found" in res.output and not (tmp_path / "metrics").exists()


def test_export_to_a_directory_or_with_selectors_on_a_run_directory(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    res = runner.invoke(app, ["export", str(run), "--format", "asterix062", "--out", str(tmp_path)])
    _one_line_exit_2(res)
    assert f"--out {tmp_path}: is a directory" in res.output
    res = runner.invoke(app, ["export", str(run), "--format", "asterix062", "--out", str(tmp_path / "t.ast"),
                              "-c", "baseline"])
    _one_line_exit_2(res)
    assert "--config / --seed go with a manifest" in res.output and not (tmp_path / "t.ast").exists()


def test_render_tex_with_no_template_anywhere(tmp_path, monkeypatch):
    """An empty --templates folder is fine while a family ships templates (tests/plugin's does);
    with none anywhere there is nothing to render."""
    from isac_cli import plugins

    (tmp_path / "empty").mkdir()
    monkeypatch.setattr(plugins, "template_dirs", lambda: [])
    res = runner.invoke(app, ["render-tex", "--out", str(tmp_path), "--templates", str(tmp_path / "empty")])
    _one_line_exit_2(res)
    assert "no *.tex.j2 templates in it, nor in any family's folder" in res.output
    monkeypatch.setattr(plugins, "template_dirs", lambda: [ROOT / "templates"])
    res = runner.invoke(app, ["render-tex", "--out", str(tmp_path), "--templates", str(tmp_path / "empty")])
    assert res.exit_code == 2 and "metrics.parquet: not found" in res.output  # past the check


@pytest.mark.parametrize("over, field", [
    ({"num_cpi": True}, "num_cpi"),
    ({"seeds": [True]}, "seeds"),
    ({"configurations": {"a": {"srs": {"num_occasions": False}}}}, "configurations.a.srs.num_occasions"),
    ({"configurations": {"a": {"tracker": {"confirm_m": True}}}}, "configurations.a.tracker.confirm_m"),
    ({"configurations": {"a": {"gnb": {"position_m": [True, 0.0, 10.0]}}}}, "configurations.a.gnb.position_m"),
    ({"configurations": {"a": {"sensing": {"range_gate_m": [True, 200.0]}}}}, "configurations.a.sensing.range_gate_m"),
    ({"configurations": {"a": {"tracker": {"height_prior_m": False}}}}, "configurations.a.tracker.height_prior_m"),
])
def test_a_boolean_where_a_number_goes_is_an_error(tmp_path, over, field):
    """pydantic's lax mode would read ``true`` as 1 (1.0)."""
    res = runner.invoke(app, ["validate", str(_manifest(tmp_path, **over))])
    _one_line_exit_2(res)
    assert f": {field}: got " in res.output and "a number, not a boolean" in res.output


def test_booleans_still_go_where_booleans_go(tmp_path):
    res = runner.invoke(app, ["validate", str(_manifest(tmp_path, configurations={"a": {"sensing": {"gated_map": False}}}))])
    assert res.exit_code == 0, res.output


def test_run_out_on_a_file_names_the_option(tmp_path):
    (tmp_path / "afile").write_text("x")
    res = runner.invoke(app, ["run", str(_manifest(tmp_path)), "--out", str(tmp_path / "afile")])
    _one_line_exit_2(res)
    assert f"--out {tmp_path / 'afile'}: not a directory" in res.output
    assert (tmp_path / "afile").read_text() == "x"


@pytest.mark.parametrize("argv, needle", [
    (["-c", "baseline", "-c", "baselin"], "--config: got 'baselin'; expected one of ['baseline']"),
    (["-s", "7", "-s", "9999"], "--seed: got 9999; expected one of [7]"),
])
def test_a_selector_that_names_nothing_is_refused(tmp_path, argv, needle):
    """A typo in -c / -s is one line naming the value and what exists, before anything runs
    (it used to be ignored beside a valid value)."""
    m = _manifest(tmp_path)
    res = runner.invoke(app, ["run", str(m), "--out", str(tmp_path / "out"), *argv])
    _one_line_exit_2(res)
    lines = [ln for ln in res.output.strip().splitlines() if ln]
    assert len(lines) == 1 and needle in lines[0] and str(m) in lines[0], res.output
    assert not (tmp_path / "out").exists()


def test_two_manifests_of_one_campaign_name_are_refused(tmp_path):
    """Their runs would land in one directory, the second overwriting the first."""
    a = _manifest(tmp_path)
    b = tmp_path / "b.yaml"
    b.write_text(a.read_text().replace("configurations:", "tracker: {sigma_range_m: 4.0}\nconfigurations:"))
    res = runner.invoke(app, ["run", str(a), str(b), "--out", str(tmp_path / "out")])
    _one_line_exit_2(res)
    err = [ln for ln in res.output.strip().splitlines() if ln]
    assert len(err) == 1 and f"{b}: campaign: got 'smoke', also the campaign of {a}" in err[0], res.output
    assert not (tmp_path / "out").exists()
    res = runner.invoke(app, ["validate", str(a), str(b)])  # each valid alone: a warning, exit 0
    assert res.exit_code == 0, res.output
    assert f"warning: {b}: campaign 'smoke' is also the campaign of {a}" in res.output


@pytest.mark.parametrize("argv, needle", [
    (["bench", "--repeat", "0"], "--repeat"),
    (["compare", "--reference", "{tmp}", "--out", "{tmp}", "--rel-tol", "nan"], "--rel-tol: got nan"),
    (["compare", "--reference", "{tmp}", "--out", "{tmp}", "--rel-tol", "-1"], "--rel-tol: got -1.0"),
    (["compare", "--reference", "{tmp}", "--out", "{tmp}", "--rel-tol", "inf"], "--rel-tol: got inf"),
    (["calibrate", "jitter", "{m}", "-c", "baseline", "--target-snr-db", "nan"], "--target-snr-db: got nan"),
    (["calibrate", "jitter", "{m}", "-c", "baseline", "--target-snr-db", "inf"], "--target-snr-db: got inf"),
])
def test_numeric_options_outside_their_domain(tmp_path, argv, needle):
    """A count below one or a non-finite tolerance / target is refused before any work."""
    (tmp_path / "tex").mkdir()
    m = _manifest(tmp_path)
    res = runner.invoke(app, [a.format(tmp=tmp_path, m=m) for a in argv])
    _one_line_exit_2(res)
    assert needle in res.output, res.output


def test_templates_default_from_any_directory(tmp_path, monkeypatch):
    """Outside the project root the default --templates is the project's own folder (a folder
    named templates in the current directory wins; an explicit one is taken as given)."""
    from isac_cli.cli import PROJECT_TEMPLATES, _templates

    monkeypatch.chdir(tmp_path)
    assert _templates(None) == PROJECT_TEMPLATES == ROOT / "templates"
    (tmp_path / "templates").mkdir()
    assert _templates(None) == Path("templates")
    assert _templates(tmp_path / "x") == tmp_path / "x"


@pytest.mark.parametrize("port", ["²", "٣"])
def test_a_port_of_non_ascii_digits_is_refused(tmp_path, port):
    """str.isdigit() holds for '²' (int() then raised a traceback) and '٣' (read as port 3)."""
    pytest.importorskip("fastapi")
    res = runner.invoke(app, ["dashboard", "--run", str(tmp_path), "--listen", f"127.0.0.1:{port}"])
    _one_line_exit_2(res)
    assert "expected HOST:PORT" in res.output, res.output
