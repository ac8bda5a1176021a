"""The coverage family (issue 21): LOS visibility and detection probability of a UAV transit in the
street canyon over a grid of gNB mounting heights and UAV altitudes (campaigns/coverage.yaml),
the visibility heat-map the paper's future work asks for."""

from ...plugins import Family

FAMILY = Family("coverage", __name__, metrics={"coverage": "metrics"}, modules=("macros", "figures"), doc=__doc__)
