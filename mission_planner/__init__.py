"""Mission planner process of auvsim: measured navigation in; references, the mission plan,
mission status and POI detections out. The pure planning core is `mission_planner.core`."""
