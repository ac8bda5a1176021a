"""The testbed family: the impairment profile's deflation-rank sweep (campaigns/testbed_rank.yaml)
and the one calibration of the profile (``isac calibrate jitter``, :mod:`.calibration`)."""

from ...plugins import Family

FAMILY = Family("testbed", __name__, modules=("macros",), doc=__doc__)
