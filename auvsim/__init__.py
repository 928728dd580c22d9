"""auvsim: launcher, scenario schema and shared bus helpers of the AUV mission simulator."""
