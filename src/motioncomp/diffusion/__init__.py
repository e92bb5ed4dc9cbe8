"""Diffusion policies: the schedule (home of the ε/x0/score conversions), representation, Policy, training, checkpoints."""
