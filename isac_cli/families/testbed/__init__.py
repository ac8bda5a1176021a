"""The testbed family: the impairment profile's deflation-rank sweep (the ``_testbed`` twins of
campaigns/detector_pd.yaml)
and the one calibration of the profile (``isac calibrate jitter``, :mod:`.calibration`)."""

from ...plugins import Family

FAMILY = Family("testbed", __name__, modules=(), doc=__doc__)
