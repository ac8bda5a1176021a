"""Macro families of multistatic_numbers.tex, multistatic_campaign_numbers.tex, hybrid_numbers.tex
and the cells tables: the table's cells (campaigns/multistatic.yaml) and the offline fusion proof
(campaigns/fusion.yaml)."""

from ...plugins import macro_family
from .metrics import CELLS

for _fam, _conf, _label in CELLS:
    macro_family(_fam, "multistatic", _conf, doc=f"multistatic cell {_label}, 5 seeds")
# the ULA + 2 UE cell's two fixes (issue 23 part 4), beside the paper's configuration MSb
macro_family("MSbPairGate", "multistatic", "ula_2ue_pairgate", doc="ULA + 2 UEs, a range gate per pair (85 / 200 m)")
macro_family("MSbStrongest", "altitude_mechanisms", "ula_2ue_strongest",
             doc="ULA + 2 UEs, the strongest detection per pair and CPI")
macro_family("MSfusSingle", "fusion", "single_pair", doc="offline: one 3-D pair, no vertical aperture")
macro_family("MSfusGood", "fusion", "two_pair", doc="offline: two pairs, strong GDOP")
macro_family("MSfusWeak", "fusion", "two_pair_colinear", doc="offline: two pairs, near-colinear UE2")
macro_family("MSfusHybrid", "fusion", "hybrid", doc="offline: two pairs + UPA elevation")
