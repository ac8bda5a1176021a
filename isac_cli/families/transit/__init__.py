"""The transit family: the paper's flat-LOS transit, the street canyon and the tracker ablations
(campaigns/flat_los.yaml, nlos.yaml). Its ``measurement`` and ``tracking`` metric families score
every campaign that detects and tracks (paper Sec. Metric definitions, Filter Consistency)."""

from ...plugins import Family

FAMILY = Family("transit", __name__, metrics={"measurement": "metrics", "tracking": "metrics"},
                modules=("macros", "figures", "claims"), doc=__doc__)
