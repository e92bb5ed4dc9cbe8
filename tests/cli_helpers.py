"""Running the console entry point in-process from tests: exit code and captured output."""

from motioncomp.cli.main import main


def run_cli(argv, capsys):
    """``main(argv)`` -> (exit code, captured stdout/stderr); 0 when it returns normally."""
    try:
        main(argv)
        code = 0
    except SystemExit as e:
        code = e.code
    return code, capsys.readouterr()
