"""viz: the run recorder (Rerun `.rrd`, optional live viewer).

`viz.recording.Recorder` turns decoded bus messages into Rerun entities, `viz.replay` builds a
recording from a run's event log, `python -m viz` records a run live as a lockstep participant.
Importing the package turns Rerun's usage analytics off before Rerun is imported (`_analytics`).
"""
from viz import _analytics

_analytics.disable()
