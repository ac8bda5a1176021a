"""The multi-UAV family (issue 21): several simultaneous targets in one scene
(campaigns/multi_uav.yaml, campaigns/crossing.yaml), scored by CLEAR-MOT MOTA / MOTP, IDF1
overall and per target, identity switches per target-transit, time to the first confirmed
track, track purity and GOSPA per target (:mod:`isac_cli.metrics.mot`); and the resolution study
(campaigns/resolution.yaml): the probability that two UAVs are two peaks against their
separation in range and Doppler cells."""

from ...plugins import Family

FAMILY = Family("multi_uav", __name__, metrics={"multi_target": "metrics", "resolution": "metrics"}, modules=("macros", "figures"),
                doc=__doc__)
