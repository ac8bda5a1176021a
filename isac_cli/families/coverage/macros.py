"""Macro families of coverage_numbers.tex: one per cell of campaigns/coverage.yaml's grid
(gNB height x UAV altitude), named COV<gNB><UAV> with letters (LaTeX names take no digits), and
the random-transit campaigns pooled over their paths (RNDflat, RNDcanyon)."""

from ...plugins import macro_family

GNB_HEIGHTS_M = (10, 25, 40)
UAV_ALTITUDES_M = (30, 50, 70, 90, 120)
LETTERS = "ABCDE"
BISTATIC_UE_AZIMUTHS_DEG = (180, 150, 120, 90, 60, 30, 0)  # campaigns/bistatic_angle.yaml: UE around the target


def bistatic_configuration(azimuth_deg: int) -> str:
    return f"phi{azimuth_deg:03d}"


def configuration(gnb_m: int, uav_m: int) -> str:
    return f"g{gnb_m}_u{uav_m}"


for i, gh in enumerate(GNB_HEIGHTS_M):
    for k, ua in enumerate(UAV_ALTITUDES_M):
        macro_family(f"COV{LETTERS[i]}{LETTERS[k]}", "coverage", configuration(gh, ua), target="uav1",
                     doc=f"gNB at {gh} m, UAV at {ua} m, street canyon")

# the random-transit campaigns: every configuration (path) and seed pooled, target uav1
macro_family("RNDflat", "random_transits", None, target="uav1", doc="50 random paths x 3 seeds, flat LOS")
macro_family("RNDcanyon", "random_transits_canyon", None, target="uav1", doc="the same paths, street canyon")
# the bistatic-angle sweep, every configuration (UE placement) and seed pooled
macro_family("BIA", "bistatic_angle", None, target="uav1", doc="bistatic angle 12-125 deg at fixed echo SNR and range rate")
