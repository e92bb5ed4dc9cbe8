"""Bad input through the real console script: exit 2, one short message naming the input, no traceback, nothing written.

Every case runs the console entry point on the tiny fixtures of ``bad_input_fixtures.py``, built once: one
case per command and every usage case as the real ``motioncomp`` script in a subprocess (a small thread
pool runs them side by side), the rest through ``main(argv)`` in this process. ``{name}`` in a case is a fixture's path,
``{out}`` a fresh path in the case's own folder. The bulk of the newer cases is marked ``slow``
(``-m "not slow"`` runs one or two of each class). A case marked ``usage`` is a malformed argument
that tyro reports with its usage box; every other case must end with one ``motioncomp: error:``
line that contains the needle (any lines before it must be ``motioncomp: warning:`` lines).
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from bad_input_cases import CASES
from bad_input_fixtures import build, snapshot

# The console script next to this interpreter (a venv's bin/), else the same entry point through -c.
_SCRIPT = Path(sys.executable).with_name("motioncomp")
EXE = [str(_SCRIPT)] if _SCRIPT.is_file() else [
    sys.executable, "-c", "import sys; from motioncomp.cli.main import main; sys.argv[0] = 'motioncomp'; main()"]
NP = "--no-progress"
PROGRESS = ("generate", "train", "sample", "compose", "toy2d", "reproduce")  # the commands that take NP


@pytest.fixture(scope="module")
def fixtures(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad_input")
    f = build(root / "in")
    return root, f


def _run_case(root: Path, f: dict, case: tuple) -> tuple:
    name, args, needle = case[:3]
    out = root / "cases" / name
    out.mkdir(parents=True)
    argv = [a.format(out=out, **f) for a in args.split()]
    if argv[0] in PROGRESS:
        argv.append(NP)
    before = snapshot(root / "in")
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "PYTHONWARNINGS": "ignore"}
    p = subprocess.run(EXE + argv, capture_output=True, text=True, env=env, timeout=300)
    changed = snapshot(root / "in") != before or snapshot(out) != {}
    return p.returncode, p.stderr, changed


def _run_in_process(root: Path, f: dict, case: tuple, capsys) -> tuple:
    """The same as :func:`_run_case` through ``main(argv)`` in this process (no interpreter start-up)."""
    import torch
    from cli_helpers import run_cli

    out = root / "cases" / case[0]
    out.mkdir(parents=True)
    argv = [a.format(out=out, **f) for a in case[1].split()]
    before, threads = snapshot(root / "in"), torch.get_num_threads()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code, cap = run_cli(argv + ([NP] if argv[0] in PROGRESS else []), capsys)
    torch.set_num_threads(threads)
    return code, cap.err, snapshot(root / "in") != before or snapshot(out) != {}


@pytest.fixture(scope="module")
def results(fixtures, request):
    """The subprocess cases' results, run side by side (``-m "not slow"`` leaves them out)."""
    root, f = fixtures
    selected = {item.callspec.params["case"][0] for item in request.session.items
                if getattr(item, "originalname", None) == "test_bad_input_subprocess"}
    todo = [c for c in CASES if c[0] in selected]
    workers = int(os.environ.get("MOTIONCOMP_TEST_WORKERS", "4"))
    with ThreadPoolExecutor(workers) as pool:
        done = pool.map(lambda c: _run_case(root, f, c), todo)
        return {c[0]: r for c, r in zip(todo, done)}


def test_there_are_enough_cases_and_every_command_is_covered():
    from motioncomp.cli.main import collect_commands

    assert len(CASES) >= 80 and len({c[0] for c in CASES}) == len(CASES)
    covered = {c[1].split()[0] for c in CASES}
    assert set(collect_commands()) <= covered


def _check(case: tuple, code: int, err: str, changed: bool) -> None:
    assert code == 2, (code, err[-2000:])
    assert "Traceback" not in err, err[-2000:]
    assert not changed, "an output was created or changed"
    if len(case) > 3:  # tyro's usage box
        assert case[2] in err, err
        return
    lines = err.strip().splitlines()
    assert lines and lines[-1].startswith("motioncomp: error: "), err
    assert all(l.startswith("motioncomp: warning: ") for l in lines[:-1]), err
    assert len(lines[-1]) < 400 and case[2] in lines[-1], lines[-1]


# One case per command (and every tyro usage case) runs through the real console script in a subprocess: the exit
# code, the one-line message and the missing traceback as a user sees them. The rest run the same entry point
# in-process (``main(argv)``), which checks the same things without an interpreter start-up per case.
SUBPROCESS = tuple(dict.fromkeys([c[0] for c in CASES if len(c) > 3] + list(
    {c[1].split()[0]: c[0] for c in reversed(CASES)}.values())))


@pytest.mark.slow
@pytest.mark.parametrize("case", [c for c in CASES if c[0] in SUBPROCESS], ids=lambda c: c[0])
def test_bad_input_subprocess(results, case):
    _check(case, *results[case[0]])


@pytest.mark.slow
@pytest.mark.parametrize("case", [c for c in CASES if c[0] not in SUBPROCESS], ids=lambda c: c[0])
def test_bad_input(fixtures, case, capsys):
    _check(case, *_run_in_process(*fixtures, case, capsys))


# Cases that need no fixture, one or two per command: in-process, so they run in the fast loop too.
IN_PROCESS = ("gen-seed-negative", "gen-bad-spec", "gen-n-text", "plot-missing", "train-missing-data",
              "sample-missing-run", "toy-n-zero", "repro-only-bogus", "many-bad-spec", "bench-out-suffix", "unknown-command",
              "exec-missing", "export-missing")


@pytest.mark.parametrize("case", [c for c in CASES if c[0] in IN_PROCESS], ids=lambda c: c[0])
def test_bad_input_in_process(case, tmp_path, capsys):
    from cli_helpers import run_cli

    out = tmp_path / case[0]
    out.mkdir()
    argv = [a.format(out=out) for a in case[1].split()]
    code, cap = run_cli(argv + ([NP] if argv[0] in PROGRESS else []), capsys)
    _check(case, code, cap.err, snapshot(out) != {})


@pytest.mark.slow
def test_sets_outside_the_joint_limits_are_counted_and_warned_about(fixtures):
    """Analysis commands accept them with a warning; written sets record the count (training refuses: a case above)."""
    from motioncomp.commands.workflows import record_limits
    from motioncomp.trajectories import TrajectorySet, load_trajectories

    root, f = fixtures
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    p = subprocess.run(EXE + ["evaluate", str(f["outside_limits"]), str(f["data"])], capture_output=True, text=True,
                       env=env, timeout=300)
    assert p.returncode == 0 and "motioncomp: warning: 6 of 6 trajectories" in p.stderr, p.stderr
    assert load_trajectories(f["traj"]).meta["outside_joint_limits"]["count"] == 0  # written by `sample`
    ts = load_trajectories(f["data"])
    bad = TrajectorySet(q=ts.q.copy(), meta={})
    bad.q[1, 3, 0] += 4.0
    assert record_limits(bad, "samples") == 1
    assert bad.meta["outside_joint_limits"]["count"] == 1 and bad.meta["outside_joint_limits"]["max_excess_rad"] > 1
