# Beyond the paper's tracker, in its regime (issue 14 part 3): the flat-LOS transit under the
# testbed impairment profile (isac_cli/config/profiles/testbed.yaml), the paper's tracker beside
# the tracker of its future work on the same detections (tracker-only configurations share the
# cached sensing stage, so every comparison is paired by seed).
extends: flat_los.yaml
campaign: tracker_testbed
description: >-
  Flat-LOS transit, testbed impairment profile, 20 seeds; the paper's tracker (gated Hungarian,
  1-of-1, coast 5, three-slot pool) against the cone-angle bearing model, JPDA/PDA with spawn
  suppression, duplicate merging and fragment stitching.
seeds: [1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010,
        1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020]
impairments: {profile: testbed}
metrics:
  families: [measurement, tracking, identity]
notes:
  identity: >-
    Identity is scored by the identity family (isac_cli/metrics/identity.py): CLEAR-MOT matching
    and IDF1 with the continuity rule's association (on-target detections, decided in measurement
    space), so the -8 m range bias, which puts the 2-D track ~20 m off in x, does not drop the
    target from a position gate; a reused pool slot is a new identity. target_identities is the
    number of identities the transit is matched to (the goal: <= 1.2 on average).
  parameters: >-
    The tracker configurations keep the paper's noise model (sigma_R 8 m, sigma_v 0.89 m/s,
    sigma_az 9 deg, gate 16) and CV model; what they change is the bearing model, the
    association, spawning, merging and identity management. Nothing here is tuned to this
    campaign's metrics: P_D = 0.9 is JPDA's default, the merge gate the 2-dof 4.0 of the
    baseline's merger, the stitching gate the 99 % point of chi2(4).
configurations:
  baseline: {}                  # the paper's tracker, as flat_los.yaml states it
  cone:                         # + the ULA's cone-angle bearing model asin(sin az cos el)
    tracker: {azimuth_model: cone, id_policy: unique}
  jpda:                         # + JPDA/PDA: every gated detection updates, none re-spawns
    tracker: {associator: jpda, id_policy: unique}
  plus:                         # the tracker beyond the paper's: all of it
    tracker:
      azimuth_model: cone
      associator: jpda
      spawn_suppression: true
      merge: true
      id_policy: unique
      stitching: {enabled: true}
  plus_azimuth:                 # plus without the cone model (what the track management alone does)
    tracker:
      associator: jpda
      spawn_suppression: true
      merge: true
      id_policy: unique
      stitching: {enabled: true}
  # -- the same two trackers in the ideal receiver (flat_los.yaml's regime, 20 seeds): what
  #    the tracker beyond the paper's costs or gains where there is nothing to fragment
  baseline_ideal:
    impairments: {profile: ideal}
  plus_ideal:
    impairments: {profile: ideal}
    tracker:
      azimuth_model: cone
      associator: jpda
      spawn_suppression: true
      merge: true
      id_policy: unique
      stitching: {enabled: true}
