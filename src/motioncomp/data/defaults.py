"""Defaults of demonstration generation, importable without loading the robot model or the IK solver."""

DEFAULT_DT = 1.0 / 20.0  # s, the control period
DEFAULT_HORIZON = 64  # control steps L
