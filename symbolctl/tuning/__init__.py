"""Tuning partitions: the tuning report, the Table 2 protocol and their pictures."""
