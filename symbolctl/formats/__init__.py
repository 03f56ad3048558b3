"""Every file symbolctl reads or writes, one module per format: its types, reader, writer and checks.

The relations config (`config`), scenes, goals, labelled examples, traces (`trace`, `trace_mcap`), the
PDDL model (`pddl`), the skill library (`skills`), the waypoint plan (`plan`), the cell (`cell`, read
from cell.yaml by `cell_yaml`) and demonstration scripts (`script`). Each versioned; each value checked
by the one rule of `symbolctl.values`, with file:line.
"""
