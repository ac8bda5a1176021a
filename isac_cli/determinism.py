"""The compute boundary: every node of the stage graph computes with one BLAS / OpenMP thread.

A threaded BLAS may split a reduction differently with 1, 2 or 4 threads, and the last bits of a
float32 matrix product then depend on how the *calling process* was started (a pool worker, a
Dask worker, a live process, a notebook with ``OPENBLAS_NUM_THREADS=8``). Runs are parallelised
over processes, never inside one, so each node pins its thread pools to one thread for exactly
the time it computes (``threadpoolctl``) and restores them after: the same manifest and seed give
the same bytes whatever the environment variables, the process or the import order.

Environment variables alone cannot do this: they are read once, when a BLAS library loads, and a
library loaded before the variable was set (or a user's own setting) wins.
"""

from __future__ import annotations

import contextlib
import functools
from typing import Callable, TypeVar

F = TypeVar("F", bound=Callable)

_CONTROLLER = None


def _controller():
    """One ``ThreadpoolController`` per process, built after every BLAS the nodes use is loaded
    (numpy's and scipy's OpenBLAS are separate libraries): listing the pools costs ~1.5 ms, a
    limit on a built controller ~10 us."""
    global _CONTROLLER
    if _CONTROLLER is None:
        import numpy  # noqa: F401
        import scipy.linalg  # noqa: F401  (loads scipy's own OpenBLAS)
        from threadpoolctl import ThreadpoolController

        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER


@contextlib.contextmanager
def one_thread():
    """Every BLAS / OpenMP pool of this process at one thread inside the block (re-entrant)."""
    with _controller().limit(limits=1):
        yield


def compute_boundary(fn: F) -> F:
    """Decorator: ``fn`` runs inside :func:`one_thread` (a node's compute, a per-CPI step)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with one_thread():
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def thread_counts() -> dict[str, int]:
    """``{library path: threads}`` of every pool the controller knows (for tests and ``bench``)."""
    return {lib.filepath: lib.num_threads for lib in _controller().lib_controllers}
