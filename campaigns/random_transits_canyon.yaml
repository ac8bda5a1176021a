# Random transits, street canyon (issue 21): the 50 paths x 3 seeds of random_transits.yaml (its notes
# say how they are drawn) through the paper's pipeline and tracker in the six-building canyon.
extends: random_transits.yaml
campaign: random_transits_canyon
description: 50 random 41 s two-leg paths at 55 m, 1.0-2.2 m/s, street canyon; 3 seeds each.
scene: ../scenes/street_canyon.yaml
