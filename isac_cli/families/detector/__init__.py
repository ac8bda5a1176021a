"""The detector family: target-absent false-alarm rates and the two-step CFAR calibration, P_D
against RCS, range and crossing speed, and the CA / OS / GO comparison (campaigns/detector_pfa,
detector_pd, detector_speed, cfar_compare; paper App. Detector characterization)."""

from ...plugins import Family

FAMILY = Family("detector", __name__,
                metrics={"detector_pfa": "metrics", "detector_pd": "metrics", "cfar_compare": "metrics"},
                pooled={"detector_pfa": "metrics", "cfar_compare": "metrics"},
                modules=("macros", "figures", "claims"), doc=__doc__)
