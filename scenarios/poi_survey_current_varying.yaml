# Variant of poi_survey_current.yaml (see there and poi_survey.yaml): the current moves. Its
# constant part is gone; instead a Gauss-Markov current of mean 0.1 m/s towards east (the
# constant current of poi_survey_current) wanders by 0.03 m/s in speed (correlation time 100 s)
# and 15 deg in direction (200 s), clamped to 0 ... 0.2 m/s, and a current against depth adds a
# shear: 0.04 m/s towards north-east at the surface, none from 6 m down (the transit and survey
# fly at 3 m, so the hull meets 0.02 m/s of it there, more on its dives and climbs). The survey
# and mapping fly through it with the gains of the base; the truth log (AUV_STATE.current_ned)
# and the recording carry the current the hull met. Pass criterion as the base: coverage >= 90 %.
extends: poi_survey_current.yaml
name: poi_survey_current_varying
description: Case study 1 mission as poi_survey_current, in a Gauss-Markov current (0.1 m/s east on average) with a shear near the surface
environment:
  current_ned_m_s: [0.0, 0.0, 0.0]
  current_gauss_markov:
    speed: {mean_m_s: 0.1, std_m_s: 0.03, mu_per_s: 0.01, min_m_s: 0.0, max_m_s: 0.2}
    direction: {mean_deg: 90.0, std_deg: 15.0, mu_per_s: 0.005}
  current_profile:
    - {depth_m: 0.0, speed_m_s: 0.04, direction_deg: 45.0}
    - {depth_m: 6.0, speed_m_s: 0.0, direction_deg: 45.0}
success: {coverage_min: 0.9}
