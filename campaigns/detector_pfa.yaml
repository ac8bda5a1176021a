# Target-absent replay of the flat scene (paper Appendix Detector characterization, "Realized
# false-alarm rate"): static clutter, the emulator's thermal noise and the residual CFO, no UAV
# echo. The CFAR margin histogram of every gated cell is exported; the detector_pfa family reads
# the realized P_FA at the empirical (alpha = 1), closed-form and calibrated thresholds off it.
extends: flat_los.yaml
campaign: detector_pfa
description: Target-absent flat scene; realized P_FA of OS-CFAR, offset learned on 4 seeds, measured on 4 others.
seeds: [2001, 2002, 2003, 2004, 2005, 2006, 2007, 2008]
profile_twins: [testbed]   # every configuration again under the testbed profile as <name>_testbed (issue 23)
twin_overrides:   # each twin's CFAR offset is learned on its own profile's target-absent seeds 2001-2004
  testbed: {sensing: {cfar: {offset_db: -2.870}}}   # isac calibrate cfar --profile testbed (threshold 5.40 dB)
notes:
  split: >-
    Seeds 2001-2004 (sensing.cfar.calibration_seeds) are the learning set: the calibration offset
    is the smallest histogram edge whose pooled exceedance is at most the nominal 1e-4, minus the
    closed-form alpha_OS. Seeds 2005-2008 are held out and measure the calibrated rate.
  calibration: >-
    Two steps. (1) Run this campaign; `isac calibrate cfar` (`--profile testbed` for the
    testbed twins) prints the offset learned on the pooled learning histogram (it does not depend on offset_db:
    the histogram is of the raw margin, before alpha). (2) Write it as offset_db here and in every
    manifest that runs the calibrated detector (detector_pd, detector_speed, flat_los
    configuration calibrated). render-tex prints CAMPpfaCalDb only while the pooled learning runs
    reproduce the stated value (otherwise it is undetermined).
targets: []
num_cpi: 64
sensing:
  cfar:
    threshold_mode: calibrated
    # learned on the pooled histogram of seeds 2001-2004 (see notes.calibration): the smallest edge
    # with realized P_FA <= 1e-4 is 5.45 dB; 10 log10 alpha_OS(1e-4) = 8.270 dB; offset -2.820 dB
    offset_db: -2.820
    calibration_seeds: [2001, 2002, 2003, 2004]
  export_margins: true
  rd_snapshot_cpis: []
metrics:
  families: [detector_pfa]
configurations:
  baseline: {}
