"""The multistatic family: one gNB, one or two UEs, ULA or UPA (campaigns/multistatic.yaml: the
paper's table and the hybrid row it could not measure) and the offline fusion proof
(fusion.yaml); paper App. "Multistatic geometry"."""

from ...plugins import Family

FAMILY = Family("multistatic", __name__, metrics={"fusion": "metrics"},
                modules=("macros", "figures", "claims"), doc=__doc__)
