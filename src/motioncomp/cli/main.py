"""``motioncomp`` entry point: collects the subcommands and turns bad input into one-line errors.

Each ``motioncomp.cli.<area>`` module exposes ``COMMANDS``, a dict from subcommand name to a
typed function whose docstring is its ``--help``. The functions only parse and delegate to the
library.
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import Callable, Sequence

from motioncomp.errors import MotioncompError

# Pipeline order, which is also the order of `motioncomp --help`.
CLI_MODULES = ("data", "metrics", "policy", "compose", "fit", "execution", "study", "export", "explore", "bench")


def collect_commands() -> dict[str, Callable]:
    """All subcommands, in pipeline order."""
    commands: dict[str, Callable] = {}
    for name in CLI_MODULES:
        module = importlib.import_module(f"motioncomp.cli.{name}")
        commands.update(module.COMMANDS)
    return commands


def main(argv: Sequence[str] | None = None) -> None:
    """Run the CLI; exits non-zero with ``motioncomp: error: ...`` on bad input."""
    import tyro

    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        tyro.extras.subcommand_cli_from_dict(
            collect_commands(),
            prog="motioncomp",
            description="Learn robot motions with diffusion policies and compose them.",
            args=argv,
        )
    except MotioncompError as e:
        print(f"motioncomp: error: {e}", file=sys.stderr)
        sys.exit(2)
    except (FileNotFoundError, PermissionError, IsADirectoryError, NotADirectoryError) as e:
        print(f"motioncomp: error: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("motioncomp: interrupted", file=sys.stderr)
        sys.exit(130)


if __name__ == "__main__":
    main()
