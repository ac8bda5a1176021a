"""The tracker-beyond family: the paper's tracker against the cone bearing model, JPDA, spawn
suppression and fragment stitching on the same detections under the testbed profile
(campaigns/tracker_testbed.yaml), scored by identity (IDF1, CLEAR-MOT switches)."""

from ...plugins import Family

FAMILY = Family("tracker_beyond", __name__, metrics={"identity": "metrics"}, doc=__doc__)
