"""``motioncomp`` entry point: collects the subcommands and turns bad input into one-line errors.

Each ``motioncomp.cli.<area>`` module exposes ``COMMANDS``, a dict from subcommand name to a
typed function whose docstring is its ``--help``. The functions only parse and delegate to the
library.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
import threading
from typing import Callable, Sequence

from motioncomp.commands.outputs import release_outputs
from motioncomp.runtime.errors import MotioncompError

# Pipeline order, which is also the order of `motioncomp --help`.
CLI_MODULES = ("data", "imports", "metrics", "policy", "compose", "fit", "execution", "study", "export", "explore", "bench")


def collect_commands() -> dict[str, Callable]:
    """All subcommands, in pipeline order."""
    commands: dict[str, Callable] = {}
    for name in CLI_MODULES:
        module = importlib.import_module(f"motioncomp.cli.{name}")
        commands.update(module.COMMANDS)
    return commands


def _os_error(e: OSError) -> str:
    """One line for an OSError: what went wrong and with which path."""
    what = e.strerror or str(e) or type(e).__name__
    where = " -> ".join(str(f) for f in (e.filename, e.filename2) if f is not None)
    return f"{what}: {where}" if where else what


def main(argv: Sequence[str] | None = None) -> None:
    """Run the CLI; exits 2 with ``motioncomp: error: ...`` on bad input, 130 on Ctrl-C, 143 on SIGTERM."""
    import tyro

    from motioncomp.runtime.interrupts import Terminated, raise_terminated

    os.environ.setdefault("MUJOCO_GL", "egl")
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, raise_terminated) if in_main else None
    try:
        tyro.extras.subcommand_cli_from_dict(
            collect_commands(),
            prog="motioncomp",
            description="Learn robot motions with diffusion policies and compose them.",
            args=argv,
        )
    except MotioncompError as e:
        _exit(f"error: {e}", 2)
    except OSError as e:  # missing, unreadable or unwritable paths, a full disk: the input, not a bug
        _exit(f"error: {_os_error(e)}", 2)
    except MemoryError:
        _exit("error: out of memory (try a smaller --n, --horizon or --bootstrap)", 2)
    except KeyboardInterrupt as e:
        _exit(f"interrupted{f' ({e})' if str(e) else ''}", 130)
    except Terminated as e:
        _exit(f"terminated{f' ({e})' if str(e) not in ('', 'terminated') else ''}", 143)
    finally:
        release_outputs()  # the command's claims on its outputs (commands.outputs.hold_outputs)
        if in_main:
            signal.signal(signal.SIGTERM, previous)


def _exit(message: str, code: int) -> None:
    print(f"motioncomp: {message}", file=sys.stderr)
    sys.exit(code)


if __name__ == "__main__":
    main()
