"""The placement-sweep family: UE2 on a grid, per-cell range gate, ULA and UPA
(campaigns/placement_sweep.yaml, ``make sweep``; beyond the paper), scored by the UPA family's
``altitude`` metric family."""

from ...plugins import Family

FAMILY = Family("sweep", __name__, modules=("figures",), doc=__doc__)
