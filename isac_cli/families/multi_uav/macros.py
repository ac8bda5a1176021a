"""Macro families of multi_uav_numbers.tex: the k-UAV scenes of campaigns/multi_uav.yaml under the
paper's tracker (GNN) and JPDA, and the crossing pair of campaigns/crossing.yaml (render-tex
--profile testbed reads the *_testbed twins)."""

from ...plugins import macro_family

NUM_UAVS = {"One": 1, "Two": 2, "Four": 4, "Eight": 8}
for word, n in NUM_UAVS.items():
    macro_family(f"MUAV{word}", "multi_uav", f"n{n}", doc=f"{n} UAV(s), the paper's tracker (GNN)")
    macro_family(f"MUAV{word}Jpda", "multi_uav", f"n{n}_jpda", doc=f"{n} UAV(s), JPDA")
for word in ("One", "Four", "Eight"):
    macro_family(f"MUAV{word}Noimage", "multi_uav", f"n{NUM_UAVS[word]}_noimage",
                 doc=f"{NUM_UAVS[word]} UAV(s), the paper's tracker, the plain 4-bin Doppler NMS (no image band)")
SOLO = {"Two": "solo2", "Three": "solo3", "Four": "solo4"}
for word, cfg in SOLO.items():
    macro_family(f"MUAVsolo{word}", "multi_uav", cfg, doc=f"uav{cfg[-1]} of the 4-UAV scene flown alone, GNN")
macro_family("MUAVcross", "crossing", "gnn", doc="two UAVs crossing in azimuth at equal range, GNN")
macro_family("MUAVcrossJpda", "crossing", "jpda", doc="the crossing pair, JPDA")
