"""The process-wide garbage-collector setting (isac_cli.process) reaches every isac process."""

import gc
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

from isac_cli.campaign.executor import _worker_init
from isac_cli.process import GC_GEN0_THRESHOLD, tune_gc


def test_tune_gc_raises_only_the_young_threshold():
    before = gc.get_threshold()
    try:
        gc.set_threshold(700, 10, 10)
        tune_gc()
        assert gc.get_threshold() == (GC_GEN0_THRESHOLD, 10, 10)
        assert gc.isenabled()
    finally:
        gc.set_threshold(*before)


def test_pool_workers_are_tuned_before_their_jobs():
    # the run pool's own context and initializer: a spawned worker starts at CPython's default
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),)) as pool:
        assert pool.submit(gc.get_threshold).result(timeout=60)[0] == GC_GEN0_THRESHOLD


def test_console_script_tunes_before_the_command(monkeypatch):
    from isac_cli import cli

    before = gc.get_threshold()
    seen = []
    monkeypatch.setattr(cli, "app", lambda: seen.append(gc.get_threshold()[0]))
    try:
        gc.set_threshold(700, *before[1:])
        cli.main()
        assert seen == [GC_GEN0_THRESHOLD]
    finally:
        gc.set_threshold(*before)


def test_console_script_starts_blas_with_one_thread_unless_the_user_chose(tmp_path):
    """`isac` sets OPENBLAS_NUM_THREADS=1 before numpy loads; a user's own value wins."""
    import subprocess
    import sys

    probe = ("import os, sys; from isac_cli import cli; cli.app = lambda: None; "
             "assert 'numpy' not in sys.modules; cli.main(); "
             "import numpy; from threadpoolctl import threadpool_info; "
             "print(os.environ['OPENBLAS_NUM_THREADS'], "
             "max(p['num_threads'] for p in threadpool_info() if p['internal_api'] == 'openblas'))")
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["1", "1"]
    env["OPENBLAS_NUM_THREADS"] = "2"
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["2", "2"]


def test_console_script_skips_pydantic_plugin_discovery_unless_the_user_chose():
    """`isac` sets PYDANTIC_DISABLE_PLUGINS=__all__ before its first model: pydantic then returns
    no plug-ins without scanning the installed distributions; a user's own value wins."""
    import subprocess
    import sys

    probe = ("import os; from isac_cli import cli; cli.app = lambda: None; cli.main(); "
             "import importlib.metadata as md; calls = []; real = md.entry_points; "
             "md.entry_points = lambda **k: calls.append(k.get('group')) or real(**k); "
             "import pydantic.plugin._loader as L; L.entry_points = md.entry_points; "
             "from pydantic import BaseModel\n"
             "class M(BaseModel):\n    x: int = 0\n"
             "M(x=1); print(os.environ['PYDANTIC_DISABLE_PLUGINS'] or '-', 'pydantic' in calls)")
    env = {k: v for k, v in os.environ.items() if k != "PYDANTIC_DISABLE_PLUGINS"}
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["__all__", "False"]
    env["PYDANTIC_DISABLE_PLUGINS"] = "some_other_plugin"  # only that one off: the scan runs
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["some_other_plugin", "True"]
