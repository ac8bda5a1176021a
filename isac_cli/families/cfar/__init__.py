"""The CFAR family: CA / OS / GO on the same target-absent and +0 dBsm transits, the pooled ROC
and P_D at matched realized P_FA (campaigns/cfar_compare.yaml; paper App. Comparison of CFAR
estimators)."""

from ...plugins import Family

FAMILY = Family("cfar", __name__, metrics={"cfar_compare": "metrics"}, pooled={"cfar_compare": "metrics"},
                modules=("macros", "figures", "claims"), doc=__doc__)
