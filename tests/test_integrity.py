"""Issue 9 (disk, processes): what is on disk is verified before it is trusted, concurrent and
interrupted runs leave nothing partial, and the test suite leaves no state in the tree."""

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from isac_cli.campaign.stages import TIMING_ARTIFACTS
from isac_cli.cli import app
from conftest import ROOT

runner = CliRunner()
SMOKE = ROOT / "tests" / "data" / "smoke.yaml"
ISAC = Path(sys.executable).with_name("isac")
RUN = ("runs", "smoke", "baseline", "seed-7")


def _manifest(tmp_path: Path, name: str = "m.yaml", **over) -> Path:
    data = yaml.safe_load(SMOKE.read_text())
    data["scene"] = str(ROOT / "scenes" / "flat_los.yaml")
    data.update(over)
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _run(*args):
    return runner.invoke(app, [str(a) for a in args])


def _lines(text: str) -> list[str]:
    return [ln for ln in text.strip().splitlines() if ln.strip()]


# --- ways to damage a Parquet file ---------------------------------------------------------

def _truncate(p: Path):
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _garble(p: Path):
    b = bytearray(p.read_bytes())
    b[len(b) // 2: len(b) // 2 + 64] = os.urandom(64)
    p.write_bytes(bytes(b))


def _shift_ranges(p: Path):
    """A valid Parquet file with wrong content: +40 m on every excess range."""
    df = pd.read_parquet(p)
    df["excess_range_m"] = df["excess_range_m"] + 40.0
    df.to_parquet(p, index=False)


def _delete(p: Path):
    p.unlink()


DAMAGE = {"truncated": _truncate, "garbled": _garble, "shifted": _shift_ranges, "deleted": _delete}


# One computed and aggregated --out, copied into each test: runs/smoke/baseline/seed-7 (b, not
# run, differs from baseline in the tracker only, so it reuses baseline's cached sensing stage).

@pytest.fixture(scope="module")
def template(tmp_path_factory):
    d = tmp_path_factory.mktemp("template")
    m = _manifest(d, configurations={"baseline": {}, "b": {"tracker": {"sigma_range_m": 4.0}}})
    assert _run("run", m, "--out", d / "out", "-j", "1", "-c", "baseline").exit_code == 0
    assert _run("aggregate", "--out", d / "out").exit_code == 0
    return m, d / "out"


@pytest.fixture
def computed(template, tmp_path):
    m, out = template
    shutil.copytree(out, tmp_path / "out")
    return m, tmp_path / "out"


# --- 1. the stage cache -----------------------------------------------------------------------

@pytest.mark.parametrize("how", list(DAMAGE))
def test_damaged_cache_entry_is_recomputed_with_a_warning(computed, how):
    m, out = computed
    good = out.joinpath(*RUN, "detections.parquet").read_bytes()
    [cached] = list((out / "cache" / "sensing").glob("*/detections.parquet"))
    DAMAGE[how](cached)
    res = _run("run", m, "--out", out, "-j", "1", "-c", "b")
    assert res.exit_code == 0, res.output
    warnings = [ln for ln in _lines(res.stderr) if "warning" in ln]
    assert len(warnings) == 1 and str(cached) in warnings[0], res.stderr
    assert (out / "runs/smoke/b/seed-7/detections.parquet").read_bytes() == good
    assert cached.read_bytes() == good  # the entry was repaired ...
    shutil.rmtree(out / "runs")
    res = _run("run", m, "--out", out, "-j", "1", "-c", "b")  # ... and is trusted again
    assert res.exit_code == 0 and "1 run(s) computed" in res.stdout and "warning" not in res.stderr


# --- 2. completed runs ------------------------------------------------------------------------

def _scale_column(p: Path, column: str, factor: float):
    """A valid Parquet file with wrong content: one column scaled."""
    df = pd.read_parquet(p)
    df[column] = df[column] * factor
    df.to_parquet(p, index=False)


@pytest.mark.parametrize("target, how", [("detections.parquet", h) for h in DAMAGE.values()] + [
    ("run.yaml", lambda p: p.write_text("")),
    ("run.yaml", _truncate),
    ("run.yaml", lambda p: p.write_text("- just\n- a list\n")),
    ("run.yaml", lambda p: p.write_bytes(b"\xff\xfe\x00garbage: [")),
    ("timing.parquet", lambda p: _scale_column(p, "sensing_ms", 1e3)),
    ("tracker_timing.parquet", _truncate),
    ("wallclock.yaml", _delete),
    ("wallclock.yaml", lambda p: p.write_text(p.read_text().replace("run_record_sha256: ", "run_record_sha256: 0"))),
], ids=list(DAMAGE) + ["yaml-empty", "yaml-truncated", "yaml-list", "yaml-binary", "timing-edited",
                       "tracker-timing-truncated", "wallclock-missing", "wallclock-of-another-record"])
def test_damaged_run_is_recomputed_not_skipped(computed, target, how):
    m, out = computed
    run_dir = out.joinpath(*RUN)
    before = {p.name: p.read_bytes() for p in run_dir.glob("*.parquet")}
    how(run_dir / target)
    res = _run("run", m, "--out", out, "-j", "1", "-c", "baseline")
    assert res.exit_code == 0, res.output
    assert "1 run(s) computed, 0 skipped" in res.stdout
    warnings = [ln for ln in _lines(res.stderr) if "warning" in ln]
    assert len(warnings) == 1 and str(run_dir / target) in warnings[0], res.stderr
    after = {p.name: p.read_bytes() for p in run_dir.glob("*.parquet")}
    for name in before:
        if name[: -len(".parquet")] not in TIMING_ARTIFACTS:
            assert after[name] == before[name], name
    assert _run("aggregate", "--out", out).exit_code == 0
    res = _run("run", m, "--out", out, "-j", "1", "-c", "baseline")
    assert "0 run(s) computed, 1 skipped" in res.stdout and "warning" not in res.stderr


def test_records_from_before_the_digests_are_recomputed_quietly(computed):
    m, out = computed
    rec_path = out.joinpath(*RUN, "run.yaml")
    rec = yaml.safe_load(rec_path.read_text())
    rec.pop("record_sha256")
    rec_path.write_text(yaml.safe_dump(rec, sort_keys=False))
    for marker in (out / "cache").glob("*/*/done"):
        marker.write_text(marker.parent.name)  # the old marker: just the key
    res = _run("run", m, "--out", out, "-j", "1", "-c", "baseline")
    assert res.exit_code == 0 and "1 run(s) computed" in res.stdout and "warning" not in res.stderr, res.output
    assert "record_sha256" in yaml.safe_load(rec_path.read_text())
    assert all("artifacts" in yaml.safe_load(p.read_text()) for p in (out / "cache").glob("*/*/done"))


# --- 3. aggregate and render-tex verify and record their inputs -----------------------------

@pytest.fixture
def aggregated(computed):
    return computed[1]


def _shift_values(p: Path):
    """A valid Parquet file with wrong content: +40 on every metric value."""
    df = pd.read_parquet(p)
    df["value"] = df["value"] + 40.0
    df.to_parquet(p, index=False)


def test_aggregate_records_the_hash_of_everything_it_read(aggregated):
    """Aggregate reads the run records and the rows the family nodes stored, nothing else."""
    run_dir = aggregated.joinpath(*RUN)
    inputs = yaml.safe_load((aggregated / "metrics" / "inputs.yaml").read_text())
    files = inputs["runs"]["smoke/baseline/seed-7"]
    assert set(files) == {"run.yaml", "metrics.measurement.parquet", "metrics.tracking.parquet"}
    for name, h in files.items():
        assert h == _sha(run_dir / name), name
    for name in ("metrics.parquet", "configs.yaml"):
        assert inputs["outputs"][name] == _sha(aggregated / "metrics" / name)


@pytest.mark.parametrize("target, how, phrase", [
    ("metrics.measurement.parquet", _shift_values,
     "metrics.measurement.parquet altered since the run (hash mismatch); rerun `isac run`"),
    ("metrics.tracking.parquet", _truncate,
     "metrics.tracking.parquet altered since the run (hash mismatch); rerun `isac run`"),
    ("metrics.measurement.parquet", _delete, "metrics.measurement.parquet missing; rerun `isac run`"),
    ("run.yaml", lambda p: p.write_text("[1, 2]"), "run.yaml"),
])
def test_aggregate_refuses_a_run_altered_since_it_ran(aggregated, target, how, phrase):
    metrics = aggregated / "metrics" / "metrics.parquet"
    old = metrics.read_bytes()
    how(aggregated.joinpath(*RUN, target))
    res = _run("aggregate", "--out", aggregated)
    assert res.exit_code == 2, res.output
    [line] = _lines(res.output)
    assert "smoke/baseline/seed-7" in line and phrase in line and "Traceback" not in res.output
    assert metrics.read_bytes() == old  # nothing rewritten


def test_figures_read_runs_verified_as_aggregate_does(aggregated):
    """A figure reads its run through the same hash check: a tampered-but-valid table is one
    line and exit 2, not a figure drawn from it."""
    from isac_cli.report.reading import load_run
    from isac_cli.plugins import FIGURES, figure

    run_dir = aggregated.joinpath(*RUN)
    assert len(load_run(run_dir).table("detections")) > 0

    @figure("toy_smoke_ranges", "smoke")
    def _toy(out, plt):
        fig, ax = plt.subplots()
        ax.plot(load_run(out.joinpath(*RUN)).table("detections")["excess_range_m"])
        return fig

    @figure("toy_a_first", "smoke")  # drawn before the failing one (figures go in name order)
    def _first(out, plt):
        fig, ax = plt.subplots()
        ax.plot([0, 1])
        return fig

    try:
        res = _run("figures", "--out", aggregated)
        assert res.exit_code == 0 and "toy_smoke_ranges" in res.output, res.output
        figs = aggregated / "figures"
        before = {p.name: p.stat().st_ino for p in figs.iterdir()}
        _shift_ranges(run_dir / "detections.parquet")
        res = _run("figures", "--out", aggregated)
        assert res.exit_code == 2, res.output
        [line] = [ln for ln in _lines(res.output) if not ln.startswith("skipped ")]
        assert "smoke/baseline/seed-7" in line and "detections.parquet altered since the run" in line
        assert "Traceback" not in res.output
        # all or nothing: the figure drawn before the failure did not replace its old file
        assert {p.name: p.stat().st_ino for p in figs.iterdir()} == before
    finally:
        FIGURES.unregister("toy_smoke_ranges")
        FIGURES.unregister("toy_a_first")


def test_render_tex_records_and_verifies_what_aggregate_wrote(aggregated):
    tex = aggregated / "tex"
    res = _run("render-tex", "--out", aggregated, "--templates", ROOT / "templates", "--allow-missing")
    assert res.exit_code == 0, res.output
    rec = yaml.safe_load((tex / "inputs.yaml").read_text())
    assert rec["metrics.parquet"] == _sha(aggregated / "metrics" / "metrics.parquet")
    assert rec["configs.yaml"] == _sha(aggregated / "metrics" / "configs.yaml")


@pytest.mark.parametrize("target, how", [
    ("metrics.parquet", lambda p: p.write_bytes(p.read_bytes()[:-100])),
    ("metrics.parquet", lambda p: p.write_bytes(b"not parquet at all")),
    ("metrics.parquet", lambda p: pd.read_parquet(p).assign(value=lambda d: d.value + 1).to_parquet(p, index=False)),
    ("configs.yaml", lambda p: p.write_text(p.read_text().replace("num_cpi: 3", "num_cpi: 4"))),
    ("inputs.yaml", _delete),
    ("inputs.yaml", lambda p: p.write_bytes(b"\x00 not yaml [")),
], ids=["truncated", "garbage", "edited", "configs-edited", "no-record", "record-garbage"])
def test_render_tex_refuses_metrics_not_written_by_aggregate(aggregated, target, how, request):
    how(aggregated / "metrics" / target)
    res = _run("render-tex", "--out", aggregated, "--templates", ROOT / "templates", "--allow-missing")
    assert res.exit_code == 2, res.output
    [line] = _lines(res.output)
    assert target in line and "isac aggregate" in line and "Traceback" not in res.output
    if request.node.callspec.id == "record-garbage":  # there, but not a record: not "no record"
        assert "unreadable" in line and "no record" not in line
    assert not (aggregated / "tex").exists()


# --- 4. two processes on one --out -----------------------------------------------------------

def test_two_threads_compute_a_run_once(tmp_path, monkeypatch):
    import isac_cli.campaign.executor as ex
    import isac_cli.campaign.stages as st
    from isac_cli.campaign.manifest import load_campaign

    calls = []
    sens = st.STAGES[1]

    def slow(*a, **k):
        calls.append(1)
        time.sleep(0.5)
        return sens.compute(*a, **k)

    monkeypatch.setattr(ex, "STAGES", [st.STAGES[0], st.Stage(sens.name, sens.outputs, True, None, sens.slices,
                                                              slow), st.STAGES[2]])
    [job] = ex.plan(load_campaign(_manifest(tmp_path)), tmp_path / "out")
    status = []
    threads = [threading.Thread(target=lambda: status.append(ex.execute(job))) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and sorted(status) == ["done", "skipped"]
    assert ex.is_complete(job)


def test_two_processes_on_one_out_compute_a_run_once(tmp_path):
    m = _manifest(tmp_path, num_cpi=40)
    out = tmp_path / "out"
    cmd = [str(ISAC), "run", str(m), "--out", str(out), "-j", "1"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    res = [p.communicate(timeout=60) for p in procs]
    assert all(p.returncode == 0 for p in procs), res
    summaries = sorted(o.strip().splitlines()[-1].split(" in ")[0] for o, _ in res)
    assert summaries == ["0 run(s) computed, 1 skipped", "1 run(s) computed, 0 skipped"], res


# --- 5./6. killed and interrupted runs --------------------------------------------------------

try:
    import psutil
except ImportError:  # pragma: no cover
    psutil = None
needs_psutil = pytest.mark.skipif(psutil is None, reason="needs psutil")


# sitecustomize of a spawned pool worker that is slow to import pandas (cold disk, NFS home):
# a deterministic window in which the worker has Python's SIGINT handler but no initializer yet
SLOW_START = """import os, sys, time
WORKER = "--multiprocessing-fork" in sys.argv  # (spawn later sets sys.argv to the parent's)


class SlowPandas:
    def find_spec(self, name, path=None, target=None):
        if WORKER and name == "pandas":
            open(os.path.join(os.environ["ISAC_TEST_STARTING"], str(os.getpid())), "w").close()
            time.sleep(1.0)
        return None


sys.meta_path.insert(0, SlowPandas())
"""


def _start_pool_run(tmp_path, computing=True):
    """``isac run --jobs 2`` on 4 slow runs, returned once the workers compute, or (``computing``
    False) once a worker is starting up, before any pool initializer could have run."""
    m = _manifest(tmp_path, num_cpi=60, seeds=[1, 2, 3, 4])
    out = tmp_path / "out"
    env = dict(os.environ)
    if not computing:
        (tmp_path / "site").mkdir()
        (tmp_path / "site" / "sitecustomize.py").write_text(SLOW_START)
        (tmp_path / "starting").mkdir()
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(tmp_path / "site"), env.get("PYTHONPATH")]))
        env["ISAC_TEST_STARTING"] = str(tmp_path / "starting")
    proc = subprocess.Popen([str(ISAC), "run", str(m), "--out", str(out), "-j", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, env=env)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        kids = psutil.Process(proc.pid).children(recursive=True)
        if len(kids) >= 3:
            if not computing and list((tmp_path / "starting").iterdir()):
                time.sleep(0.2)
                return proc, out, psutil.Process(proc.pid).children(recursive=True)
            if computing and list((out / "cache" / "truth").glob("*/done")):
                return proc, out, kids
        time.sleep(0.01)
    proc.kill()
    pytest.fail("the pool never started")


def _reap(proc, kids):
    for p in kids:
        try:
            p.kill()
        except psutil.Error:
            pass
    proc.kill()
    proc.communicate()


@needs_psutil
def test_sigkill_of_the_parent_leaves_no_workers(tmp_path):
    proc, out, kids = _start_pool_run(tmp_path)
    try:
        os.kill(proc.pid, signal.SIGKILL)
        _, alive = psutil.wait_procs(kids, timeout=10)
        assert alive == [], [p.cmdline() for p in alive]
    finally:
        _reap(proc, kids)


@needs_psutil
@pytest.mark.parametrize("computing", [False, True], ids=["workers-starting", "workers-computing"])
def test_sigint_gives_one_line_exit_130_and_nothing_partial(tmp_path, computing):
    from isac_cli.campaign.executor import is_complete, plan
    from isac_cli.campaign.manifest import load_campaign

    proc, out, kids = _start_pool_run(tmp_path, computing)
    try:
        os.killpg(proc.pid, signal.SIGINT)  # as Ctrl-C does: the whole process group
        stdout, stderr = proc.communicate(timeout=20)
        assert proc.returncode == 130, (stdout, stderr)
        assert len(_lines(stderr)) == 1 and "interrupted" in stderr, stderr
        assert "Traceback" not in stderr + stdout
        _, alive = psutil.wait_procs(kids, timeout=10)
        assert alive == []
    finally:
        _reap(proc, kids)
    assert [p for p in out.rglob("*.tmp")] == []
    jobs = plan(load_campaign(tmp_path / "m.yaml"), out)
    finished = [j for j in jobs if (j.run_dir / "run.yaml").exists()]
    assert len(finished) < len(jobs)
    assert all(is_complete(j) for j in finished)
    for d in (out / "cache").glob("*/*"):  # a cache entry is done and whole, or has no done marker
        if (d / "done").exists():
            recorded = yaml.safe_load((d / "done").read_text())["artifacts"]
            assert all(_sha(d / f"{f}.parquet") == h for f, h in recorded.items())


# --- 7. no test state in the tree ------------------------------------------------------------

def test_the_suite_writes_no_state_into_the_tree(tmp_path):
    import tomllib

    ini = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    (tmp_path / "pyproject.toml").write_text(
        "[tool.pytest.ini_options]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in ini.items()
                                               if isinstance(v, str)))
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "conftest.py").write_text((ROOT / "tests" / "conftest.py").read_text())
    (tmp_path / "tests" / "test_h.py").write_text(
        "from hypothesis import given, settings, strategies as st\n\n"
        "@settings(deadline=None)\n@given(st.integers())\ndef test_int(x):\n    assert isinstance(x, int)\n\n"
        "def test_fails():\n    assert False\n")  # a failure makes pytest's cache write lastfailed
    env = {k: v for k, v in os.environ.items() if not k.startswith("HYPOTHESIS")}
    res = subprocess.run([sys.executable, "-m", "pytest", "-q", "tests/test_h.py"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert "1 failed, 1 passed" in res.stdout, res.stdout + res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pyproject.toml", "tests"]


def test_aggregate_refuses_a_run_directory_without_its_record(aggregated):
    """An interrupted run (its directory without run.yaml) is one line, exit 2, not silently left out."""
    metrics = aggregated / "metrics" / "metrics.parquet"
    old = metrics.read_bytes()
    hole = aggregated / "runs" / "smoke" / "baseline" / "seed-9"
    hole.mkdir()
    (hole / "truth.parquet").write_bytes(b"partial")
    res = _run("aggregate", "--out", aggregated)
    [line] = _lines(res.output)
    assert res.exit_code == 2 and "run smoke/baseline/seed-9: no run.yaml" in line
    assert metrics.read_bytes() == old


def test_wall_clock_tables_are_read_only_as_recorded(aggregated):
    """The CPU-time tables are not in run.yaml (whose bytes every process reproduces) but in
    wallclock.yaml, tied to that run.yaml: an edited timing table is refused like any artifact."""
    from isac_cli.campaign.store import IntegrityError
    from isac_cli.report.reading import load_run

    run_dir = aggregated.joinpath(*RUN)
    wall = yaml.safe_load((run_dir / "wallclock.yaml").read_text())
    assert set(wall["tables"]) == {"timing", "tracker_timing"}
    assert wall["run_record_sha256"] == yaml.safe_load((run_dir / "run.yaml").read_text())["record_sha256"]
    assert set(wall["tables"]).isdisjoint(yaml.safe_load((run_dir / "run.yaml").read_text())["artifacts"])
    first = load_run(run_dir).table("timing")
    assert len(first) > 0 and (first["sensing_ms"] > 0).all()
    _scale_column(run_dir / "timing.parquet", "sensing_ms", 1e3)
    with pytest.raises(IntegrityError, match=r"run smoke/baseline/seed-7: timing.parquet altered since the run"):
        load_run(run_dir).table("timing")


def test_the_records_parse_and_print_as_yaml_safe_load_and_safe_dump_do():
    """yamlio (libyaml under PyYAML's safe constructor and representer) reads manifests and
    records to the objects of yaml.safe_load, with its errors, and prints safe_dump's text (a
    long double-quoted scalar: the same value, broken differently)."""
    from isac_cli import yamlio
    from isac_cli.campaign import store

    doc = ("a: 1\nb: -2.5e-3\nc: .inf\nd: ~\ne: [1, 'x', true, 0x1f]\nf: {g: 2026-12-21, h: 'µs'}\n"
           "i: &k [1, 2]\nj: *k\nl: 1_000\nm: '0012'\nn: 012\n")
    assert yamlio.load_yaml(doc) == yaml.safe_load(doc)
    for f in sorted((ROOT / "campaigns").glob("*.yaml")):
        text = f.read_text()
        assert yamlio.load_yaml(text) == yaml.safe_load(text), f.name
    with pytest.raises(yaml.YAMLError):
        yamlio.load_yaml("a: [1, 2\nb: 3\n")
    with pytest.raises(yaml.constructor.ConstructorError):  # safe: no Python objects
        yamlio.load_yaml("!!python/object/apply:os.system ['true']")
    assert store.parse_yaml_mapping(b"- 1\n- 2\n") is None and store.parse_yaml_mapping(b"\xff") is None
    record = {"z": 1, "a": [0.1, 1e-300, float("inf"), None, True], "long": "word " * 40,
              "quote": "it's: a # test\nsecond line", "unicode": "σ_R = 4 m, 10⁻³", "empty": {}, "n": [[], [1]]}
    assert yamlio.dump_yaml(record) == yaml.safe_dump(record, sort_keys=False)
    assert yamlio.load_yaml(yamlio.dump_yaml(record)) == record
    # a double-quoted scalar longer than the line is broken differently, to the same value
    wrapped = {"p": "é" + " word" * 20, "q": "tab\there " * 12 + "\x07"}
    assert yaml.safe_load(yamlio.dump_yaml(wrapped)) == wrapped == yamlio.load_yaml(yaml.safe_dump(wrapped))
    if yaml.__with_libyaml__:  # the PyPI wheels carry libyaml
        assert yamlio.SAFE_LOADER is yaml.CSafeLoader and yamlio.SAFE_DUMPER is yaml.CSafeDumper


def test_a_sigterm_landing_in_a_weakref_callback_still_unwinds_the_worker(tmp_path):
    """A pool worker's SIGTERM handler raises to unwind; run inside a weakref callback (as the
    import system's module-lock callback once was, mid-import) the exception cannot propagate and
    Python would print "Exception ignored ..." and carry on. The worker delivers it again, so the
    code running afterwards unwinds, and nothing is printed."""
    script = tmp_path / "w.py"
    script.write_text(
        "import os, signal, sys, time, weakref\n"
        "from isac_cli.campaign import executor\n"
        "executor._worker_init(os.getppid())\n"
        "class A: pass\n"
        "a = A()\n"
        "def cb(ref):\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "    time.sleep(0.05)  # the handler runs here, inside the callback\n"
        "r = weakref.ref(a, cb)\n"
        "try:\n"
        "    del a\n"
        "    print('callback done', flush=True)\n"
        "    time.sleep(5)\n"
        "    print('not unwound', flush=True)\n"
        "except executor._Terminated as e:\n"
        "    print('unwound', e.code, flush=True)\n")
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=30,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert p.stdout.split("\n")[:2] == ["callback done", "unwound 143"], (p.stdout, p.stderr)
    assert p.stderr == ""
