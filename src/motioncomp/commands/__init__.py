"""What the commands share beneath the CLI: argument and output checks, and the command workflows (sample, compose, evaluate)."""
