"""scripted_references: plays the scenario's `references` schedule on AUV_REFERENCE in lockstep, the
references role of a control scenario in place of the mission planner (thesis sec. 4.3.2,
chapter 6). The pure schedule lookup is `scripted_references.core`."""
