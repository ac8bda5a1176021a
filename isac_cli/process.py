"""Process-wide settings of an ``isac`` process: the console script and every pool worker apply
:func:`tune_gc` before their imports.

Start-up creates ~2e5 long-lived objects (imported modules, pydantic validators, numba types,
scipy's distribution tables). At CPython's default gen-0 threshold (700 allocations) a one-seed
``isac run`` spends ~0.42 CPU-s, a tenth of the process, in ~450 young and 3 full collections that
walk those objects and free nothing. Raising the gen-0 threshold to :data:`GC_GEN0_THRESHOLD`
leaves reference counting to free almost everything, as before, and still collects cycles: at
most that many container objects wait for a collection (a few MB).
"""

from __future__ import annotations

import gc

#: allocations between young-generation collections [objects] (CPython's default: 700)
GC_GEN0_THRESHOLD = 100_000


def tune_gc() -> None:
    """Raise the young generation's threshold; the older generations keep theirs."""
    _, g1, g2 = gc.get_threshold()
    gc.set_threshold(GC_GEN0_THRESHOLD, g1, g2)
