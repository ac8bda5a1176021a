"""The UPA family: elevation sensing with a 2x4 planar array (campaigns/upa.yaml), its ideal-channel
observability study (upa_offline.yaml) and what biases the altitude (altitude_bias.yaml,
altitude_mechanisms.yaml); paper App. "Elevation sensing with a planar array". Its ``altitude``
metric family and offline harness (:mod:`.harness`) also serve the multistatic family."""

from ...plugins import Family

FAMILY = Family("upa", __name__,
                metrics={"upa_angles": "metrics", "upa_coherence": "metrics", "upa_ideal": "metrics",
                         "altitude_bias": "metrics", "altitude": "altitude"},
                modules=("macros", "figures"), doc=__doc__)
