"""Macro families of multi_uav_numbers.tex: the k-UAV scenes of campaigns/multi_uav.yaml under the
paper's tracker (GNN) and JPDA, and the crossing pair of campaigns/crossing.yaml (render-tex
--profile testbed reads the *_testbed twins)."""

from ...plugins import macro_family

NUM_UAVS = {"One": 1, "Two": 2, "Four": 4, "Eight": 8}
for word, n in NUM_UAVS.items():
    macro_family(f"MUAV{word}", "multi_uav", f"n{n}", doc=f"{n} UAV(s), the paper's tracker (GNN)")
    macro_family(f"MUAV{word}Jpda", "multi_uav", f"n{n}_jpda", doc=f"{n} UAV(s), JPDA")
macro_family("MUAVcross", "crossing", "gnn", doc="two UAVs crossing in azimuth at equal range, GNN")
macro_family("MUAVcrossJpda", "crossing", "jpda", doc="the crossing pair, JPDA")
