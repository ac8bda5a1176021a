"""A toy campaign family: one metric family, one macro family, one template, one figure, one claim."""

from isac_cli.plugins import Family

FAMILY = Family("toy", __name__, metrics={"toy_peak": "metrics"}, modules=("report",), templates="templates",
                campaigns="campaigns", doc=__doc__)
