"""The one exception type that the CLI turns into a one-line error message."""


class MotioncompError(Exception):
    """Bad input or an unmet precondition, reported to the user in one line without a traceback."""
