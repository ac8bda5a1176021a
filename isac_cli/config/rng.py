"""Deterministic random streams: every draw comes from SeedSequence(seed) keyed by stream."""

from __future__ import annotations

import zlib

import numpy as np


def rng_for(seed: int, stage: str, stream: str, index: int = 0) -> np.random.Generator:
    """Generator for ``(stage, stream, index)`` of run ``seed``.

    ``SeedSequence(seed, spawn_key=(crc32(stage), crc32(stream), index))`` is exactly what
    ``SeedSequence(seed).spawn`` would build for that path, but independent of call order, so a
    CPI's noise does not depend on how many CPIs were simulated before it.
    """
    key = (zlib.crc32(stage.encode()), zlib.crc32(stream.encode()), int(index))
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))
