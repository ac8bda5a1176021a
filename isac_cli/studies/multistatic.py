"""Multistatic geometry study (paper Appendix "Multistatic geometry": one gNB, two UEs).

Live campaign ``multistatic`` (campaigns/multistatic.yaml): configurations ``ula_1ue`` (A),
``ula_2ue`` (B), ``upa_1ue`` (C) of the paper's table and the hybrid ``upa_2ue`` (D) the paper
could not measure; every row is scored by the ``altitude`` family (:mod:`.altitude`).

Macro families and figures: :mod:`.reporting`.
"""

from __future__ import annotations

from . import altitude  # noqa: F401  (registers the altitude family)

# (macro family, configuration of campaign multistatic, row label) of the paper's table, and D
CELLS = (("MSa", "ula_1ue", "ULA, 1 UE"), ("MSb", "ula_2ue", "ULA, 2 UE"), ("MSc", "upa_1ue", "UPA, 1 UE"),
         ("MSd", "upa_2ue", "UPA, 2 UE (hybrid)"))
