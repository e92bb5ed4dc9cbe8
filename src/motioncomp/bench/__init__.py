"""Benchmark functions, one module per pipeline stage; `motioncomp bench` collects them."""
