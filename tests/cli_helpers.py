"""Running the console entry point from tests: in-process (exit code and captured output), or as a child that a
Ctrl-C can reach."""

import signal

from motioncomp.cli.main import main


def run_cli(argv, capsys):
    """``main(argv)`` -> (exit code, captured stdout/stderr); 0 when it returns normally."""
    try:
        main(argv)
        code = 0
    except SystemExit as e:
        code = e.code
    return code, capsys.readouterr()


def default_sigint() -> None:
    """``preexec_fn`` of a child a test sends SIGINT: a shell starts background jobs with SIGINT ignored, and an
    ignored signal stays ignored across exec (Python then installs no KeyboardInterrupt handler), so give the child
    the terminal's default back."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
