"""Process-wide settings of an ``isac`` process: the console script and every pool worker apply
:func:`tune_gc` before their imports, and the console script :func:`one_blas_thread_by_default`
before anything loads numpy and :func:`no_pydantic_plugins_by_default` before the first model
is built (its pool workers inherit the environment).

Start-up creates ~2e5 long-lived objects (imported modules, pydantic validators, numba types,
scipy's distribution tables). At CPython's default gen-0 threshold (700 allocations) a one-seed
``isac run`` spends ~0.42 CPU-s, a tenth of the process, in ~450 young and 3 full collections that
walk those objects and free nothing. Raising the gen-0 threshold to :data:`GC_GEN0_THRESHOLD`
leaves reference counting to free almost everything, as before, and still collects cycles: at
most that many container objects wait for a collection (a few MB).
"""

from __future__ import annotations

import gc
import os

#: allocations between young-generation collections [objects] (CPython's default: 700)
GC_GEN0_THRESHOLD = 100_000


def tune_gc() -> None:
    """Raise the young generation's threshold; the older generations keep theirs."""
    _, g1, g2 = gc.get_threshold()
    gc.set_threshold(GC_GEN0_THRESHOLD, g1, g2)


#: thread-count variables a BLAS / OpenMP runtime reads once, when it loads
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread_by_default() -> None:
    """Start the BLAS runtimes with one thread unless the user chose a count.

    Every node already computes on one thread (:mod:`isac_cli.determinism` pins the pools at the
    compute boundary, whatever the environment), so a larger pool is never used in an ``isac``
    process. Starting one anyway is not free: each OpenBLAS that loads (numpy's and scipy's are
    separate libraries) starts ``nproc - 1`` threads that spin while they wait, ~0.25 CPU-s on
    this 2-core machine for ``import numpy, scipy.linalg`` (0.46 -> 0.23 CPU-s). A variable the
    user set is left as it is; the bytes are the same either way (tests/test_determinism.py).
    Must run before the first ``import numpy`` of the process to have any effect.
    """
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


#: pydantic's switch for its plug-in discovery (pydantic.plugin._loader)
PYDANTIC_PLUGINS_VARIABLE = "PYDANTIC_DISABLE_PLUGINS"


def no_pydantic_plugins_by_default() -> None:
    """Skip pydantic's plug-in discovery unless the user chose otherwise.

    The first model pydantic builds scans every installed distribution's entry points for
    ``pydantic`` plug-ins (observability hooks; ``isac`` uses none): a second full scan beside
    the one for the ``isac.families`` group, ~5 % of ``isac validate`` (farm-bench, 15 pairs:
    0.95x CPU). A value the user set is left as it is. Must run before the first model is built.
    """
    os.environ.setdefault(PYDANTIC_PLUGINS_VARIABLE, "__all__")
