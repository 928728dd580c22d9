# Variant of poi_survey.yaml (see there for the sensors, clock and gains): the same three points of
# interest are known before the mission, so there is no survey: dive, shortest visit order from the
# start, map each 20 m x 4 m rectangle, surface.
extends: poi_survey.yaml
name: poi_survey_known
description: Case study 1 mission, 3 known POIs (no survey), 20 x 4 m rectangles, 100 mm thrusters
mission:
  survey: null          # no survey: nothing hidden to find
  hidden_targets: []
  pois:                 # known beforehand
    - {id: 0, position_ne_m: [15.0, -4.0]}
    - {id: 1, position_ne_m: [28.0, 5.0]}
    - {id: 2, position_ne_m: [38.0, -3.0]}
