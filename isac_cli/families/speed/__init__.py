"""The speed family: P_D against crossing speed (campaigns/detector_speed.yaml; paper App. Detector
characterization), scored by the detector family's ``detector_pd``."""

from ...plugins import Family

FAMILY = Family("speed", __name__, modules=("macros", "figures"), doc=__doc__)
