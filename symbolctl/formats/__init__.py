"""The files between stages: scenes, traces, goals and the PDDL model, each versioned."""
