"""Macro families of multicell_numbers.tex: each geometry of campaigns/multicell.yaml (street
canyon) and multicell_flat.yaml (flat), one / two / three cells, one and four UAVs, the paper's
detector beside the closed-form one (render-tex --profile testbed reads the *_testbed twins)."""

from ...plugins import macro_family

SCENES = {"canyon": "multicell", "flat": "multicell_flat"}
CELLS = {"One": 1, "Two": 2, "Three": 3}
VARIANTS = {"": "", "Cf": "_cf", "FourCf": "_n4_cf"}  # macro suffix -> configuration suffix


def configuration(scene: str, cells: int, variant: str = "") -> str:
    return f"{scene}_{cells}cell{'s' if cells > 1 else ''}{variant}"


# track-to-track fusion (covariance intersection): the canyon's configurations *_ci
CI_VARIANTS = {"CfCi": "_cf_ci", "FourCfCi": "_n4_cf_ci"}

for scene, campaign in SCENES.items():
    for word, n in CELLS.items():
        for suffix, variant in VARIANTS.items():
            macro_family(f"MC{scene}{word}{suffix}", campaign, configuration(scene, n, variant),
                         doc=f"{scene}: {n} cell(s){', closed-form CFAR' if 'cf' in variant else ''}"
                             f"{', four UAVs' if 'n4' in variant else ''}")
for word, n in list(CELLS.items())[1:]:
    for suffix, variant in CI_VARIANTS.items():
        macro_family(f"MCcanyon{word}{suffix}", "multicell", configuration("canyon", n, variant),
                     doc=f"canyon: {n} cells, closed-form CFAR{', four UAVs' if 'n4' in variant else ''}, "
                         "per-cell trackers fused by covariance intersection")
