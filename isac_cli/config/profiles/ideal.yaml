# Impairment profile "ideal": the physics floor (DESIGN.md, "Impairment profiles").
# Thermal noise, bin rounding and the ULA's cone-angle effect only: every receiver mechanism of
# isac_cli/channel/impairments.py is off (the ImpairmentConfig defaults). A manifest may still
# state explicit impairments on top (flat_los.yaml states a 1.5 Hz CFO that the gNB removes).
description: the physics floor - no receiver impairment
parameters: {}
sources: {}
