# Variant of poi_survey.yaml (see there for the sensors, clock and gains): a uniform 0.1 m/s current
# towards east, across the north-south mapping lanes. Sway (PID, integral time 17 s) holds the
# lanes, transfers and turns on the spot against it. Surge (PD, no integral: see poi_survey.yaml)
# sits drag / kp ~ 0.5 m off a point it holds against the current; the legs flown along the
# current end on their pass through the 0.5 m arrival circle, and the holds that follow them face
# north or south. Pass criterion: coverage >= 90 % (issue); 99 % is reached.
extends: poi_survey.yaml
name: poi_survey_current
description: Case study 1 mission as poi_survey, with a 0.1 m/s current across the lanes (east)
environment:
  current_ned_m_s: [0.0, 0.1, 0.0]
success: {coverage_min: 0.9}
