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
