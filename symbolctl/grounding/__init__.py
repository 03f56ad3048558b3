"""Grounding: the transform tree, and world poses into symbolic states."""
