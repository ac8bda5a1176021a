"""The detector family: target-absent false-alarm rates and the two-step CFAR calibration, P_D
against RCS and range (campaigns/detector_pfa, detector_pd; paper App. Detector
characterization), and the margin-histogram and candidate machinery the cfar and speed
families build on."""

from ...plugins import Family

FAMILY = Family("detector", __name__,
                metrics={"detector_pfa": "metrics", "detector_pd": "metrics"}, pooled={"detector_pfa": "metrics"},
                modules=("macros", "figures", "claims"), doc=__doc__)
