"""The multicell family (issue 22): several gNBs, each with its own UE(s), every pair fused in one
tracker (campaigns/multicell.yaml in the street canyon, multicell_flat.yaml in the flat scene):
the observable share of the transit per cell and over all of them, continuity over the whole
transit, horizontal and height RMSE, identities per UAV; the GDOP map of each geometry
(:mod:`.design`)."""

from ...plugins import Family

FAMILY = Family("multicell", __name__, metrics={"multicell": "metrics", "gdop": "metrics"}, modules=("macros", "figures"), doc=__doc__)
