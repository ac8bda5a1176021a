# A tiny flat-LOS campaign for the results-report tests (tests/test_report_html.py): the real
# campaign's manifest, shortened, with the ideal baseline and its testbed twin so the CAMPflat
# macros and the flat-LOS figures have data under both profiles.
extends: ../../campaigns/flat_los.yaml
campaign: flat_los
num_cpi: 6
seeds: [1001]
configurations:
  baseline: {}
  testbed: {impairments: {profile: testbed}}
