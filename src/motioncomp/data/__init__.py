"""Demonstrations: motion primitives and their spec grammar, generation through differential IK, quality, the split."""
