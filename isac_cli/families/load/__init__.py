"""The loaded-link family: the waveform-level uplink under PUSCH load, its communication KPIs, the
AGC trap and the paired idle / load differences (campaigns/load.yaml, load_agc.yaml; paper App.
Sensing on a Loaded Link). ``python -m isac_cli.families.load.cost`` splits a CPI's cost."""

from ...plugins import Family

FAMILY = Family("load", __name__, metrics={"link": "metrics"}, pooled={"link": "metrics"},
                modules=("macros", "figures", "claims"), doc=__doc__)
