"""Learning: traces cut into demonstrations, each learnt into a skill."""
