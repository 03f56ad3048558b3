"""Learning: traces cut into demonstrations, each learnt into a skill, merged into a library by role."""
