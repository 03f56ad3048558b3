"""What each command does, as a function of typed inputs that returns a typed result: the command line
(`symbolctl.cli`) parses, calls one of these and prints; a Python user calls them directly.

One module per command: `tune` (evaluate-partition), `ground`, `learn` (learn-skill), `plan`,
`replay`, `record` (sim record) and `check_cell` (sim check).
"""
