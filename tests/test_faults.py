"""Fault injection: kills and signals at named points (``MOTIONCOMP_FAULT``, see motioncomp.runtime.faults), never timing.

- ``generate --workers 2`` killed with SIGKILL leaves no worker behind; Ctrl-C stops it at once;
- a kill between a dataset's two files leaves a set that loads whole or is rejected, never a mix;
- SIGTERM or Ctrl-C during ``train`` saves the current step, and ``--resume`` is bitwise equal
  to an uninterrupted run (also after a kill mid-write left a temp file);
- ``reproduce`` killed mid-pipeline and rerun gives the uninterrupted run's results.json;
- a second ``export``, ``compose`` or ``train`` writing the output a running one has claimed is refused, naming it;
- the next write of an output removes the temporaries (and the claim) of a writer killed mid-write.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import default_sigint

from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet, load_trajectories, save_trajectories

_SCRIPT = Path(sys.executable).with_name("motioncomp")
EXE = [str(_SCRIPT)] if _SCRIPT.is_file() else [sys.executable, "-m", "motioncomp.cli.main"]
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def run(*args, fault: str | None = None, **kw) -> subprocess.CompletedProcess:
    env = {**ENV, **({"MOTIONCOMP_FAULT": fault} if fault else {})}
    return subprocess.run([*EXE, *map(str, args)], capture_output=True, text=True, env=env, timeout=600, **kw)


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def _start_generate(tmp_path: Path) -> tuple[subprocess.Popen, list[int]]:
    """``generate --workers 2`` on far more demonstrations than it will finish; returns it once both workers run."""
    p = subprocess.Popen([*EXE, "generate", "--primitive", "reach+x", "--n", "2000", "--workers", "2",
                          "--out", str(tmp_path / "ds"), "--no-progress"], env=ENV, start_new_session=True,
                         stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(_children(p.pid)) < 2:
        assert p.poll() is None, p.stderr.read()
        time.sleep(0.1)
    workers = _children(p.pid)
    assert len(workers) >= 2
    return p, workers


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_killed_generate_leaves_no_workers(tmp_path):
    p, workers = _start_generate(tmp_path)
    time.sleep(0.5)  # let the workers get busy: the point is that busy workers die too
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(map(_alive, workers)):
        time.sleep(0.05)
    assert not any(map(_alive, workers)), [w for w in workers if _alive(w)]
    assert not (tmp_path / "ds").exists()


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_ctrl_c_stops_generate_and_its_workers_at_once(tmp_path):
    p, workers = _start_generate(tmp_path)
    time.sleep(0.5)
    t0 = time.monotonic()
    os.killpg(p.pid, signal.SIGINT)  # what the terminal does: the whole process group
    code = p.wait(timeout=30)
    took = time.monotonic() - t0
    err = p.stderr.read()
    assert code == 130 and "Traceback" not in err, err
    assert took < 2.0, took  # "within a second", with slack for a loaded machine
    time.sleep(0.2)
    assert not any(map(_alive, workers))


def _small_set(spec: str, seed: int) -> TrajectorySet:
    from motioncomp.robot.fr3 import home_qpos

    q = home_qpos() + 0.01 * np.random.default_rng(seed).standard_normal((3, 5, 7))
    return TrajectorySet(q=q, ee=np.zeros((3, 5, 3)), label=np.zeros(3, dtype=np.int64),
                         meta={"spec": spec, "L": 4, "seed": seed})


def _write_in_child(path: Path, spec: str, seed: int, fault: str) -> int:
    """Save a small set at ``path`` in a child process that dies at ``fault``; its exit code."""
    code = ("import sys; sys.path.insert(0, sys.argv[1]); from test_faults import _small_set; "
            "from motioncomp.trajectories import save_trajectories; from pathlib import Path; "
            "save_trajectories(Path(sys.argv[2]), _small_set(sys.argv[3], int(sys.argv[4])))")
    env = {**ENV, "MOTIONCOMP_FAULT": fault}
    return subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent), str(path), spec, str(seed)],
                          env=env, timeout=120).returncode


def test_a_stopped_pools_manager_thread_race_is_dropped_and_other_thread_errors_still_reported(monkeypatch):
    """stop_pool kills the workers and cancels the queue; CPython's manager thread may then try to fail a cancelled
    future (InvalidStateError, a traceback after Ctrl-C in one CI run). That one error of that thread is dropped,
    and the thread is joined before stop_pool returns (at exit CPython writes to its wakeup pipe, which it closes)."""
    import threading
    from concurrent.futures import InvalidStateError, ProcessPoolExecutor

    from motioncomp.runtime import workers

    pool = ProcessPoolExecutor(1)
    pool.submit(time.sleep, 30)
    manager = pool._executor_manager_thread
    workers.stop_pool(pool)
    assert not manager.is_alive()  # joined: interpreter exit cannot race it for its wakeup pipe
    reported = []
    monkeypatch.setattr(workers, "_previous_hook", lambda args: reported.append((args.thread, args.exc_type)))
    for thread, exc in ((manager, InvalidStateError("CANCELLED")), (manager, ValueError("a real bug")),
                        (threading.current_thread(), InvalidStateError("elsewhere"))):
        threading.excepthook(threading.ExceptHookArgs((type(exc), exc, None, thread)))
    assert threading.excepthook is workers._quiet_stopped_managers
    assert reported == [(manager, ValueError), (threading.current_thread(), InvalidStateError)]


def test_a_fault_point_fires_at_its_nth_hit_with_its_signal(tmp_path, monkeypatch):
    """In-process and fast: SIGINT (Python's KeyboardInterrupt) instead of a kill, on the second dataset write only."""
    from motioncomp.runtime import faults

    monkeypatch.setattr(faults, "_hits", {})
    monkeypatch.setenv(faults.ENV, "dataset:between-writes@2!INT, atomic:elsewhere.npz")
    old, new = _small_set("reach+x", 0), _small_set("circle-yz", 1)
    save_trajectories(tmp_path / "a", old)  # the first hit passes
    # Python's own SIGINT handler raises KeyboardInterrupt; an earlier test in the same process (a local Ray, a
    # training's interrupt handler) may have left another one installed
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            save_trajectories(tmp_path / "b", new)  # the second stops between episodes.npz and meta.json
    finally:
        signal.signal(signal.SIGINT, previous)
    assert not (tmp_path / "b" / "meta.json").exists() and (tmp_path / "b" / "episodes.npz").is_file()
    ts = load_trajectories(tmp_path / "b")  # as after a kill there: the new set, whole (its meta is inside)
    assert ts.meta == new.meta and np.array_equal(ts.q, new.q)
    faults.fault_point("atomic:meta.json")  # a point that is not armed does nothing
    assert faults._hits == {"dataset:between-writes": 2}


# (kill point, over an existing set?, what loading then gives)
DATASET_KILLS = [
    ("atomic:episodes.npz", False, "absent"), ("dataset:between-writes", False, "new"), ("atomic:meta.json", False, "new"),
    ("atomic:episodes.npz", True, "old"), ("dataset:between-writes", True, "rejected"), ("atomic:meta.json", True, "rejected"),
]


@pytest.mark.slow
@pytest.mark.parametrize("fault, over, expected", DATASET_KILLS)
def test_killed_dataset_write_loads_whole_or_is_rejected(tmp_path, fault, over, expected):
    old, new = _small_set("reach+x", 0), _small_set("circle-yz", 1)
    path = tmp_path / "ds"
    if over:
        save_trajectories(path, old)
    assert _write_in_child(path, "circle-yz", 1, fault) == -signal.SIGKILL
    if expected in ("absent", "rejected"):
        with pytest.raises(MotioncompError, match="no trajectory set" if expected == "absent" else "does not match"):
            load_trajectories(path)
        return
    ts, want = load_trajectories(path), {"old": old, "new": new}[expected]
    assert ts.meta == want.meta and np.array_equal(ts.q, want.q)  # one set's arrays with that set's metadata
    save_trajectories(path, new)  # a later write cleans up the killed one's temp files
    assert not list(path.glob(".*.tmp"))


@pytest.fixture(scope="module")
def train_data(tmp_path_factory) -> Path:
    import sys as _sys

    _sys.path.insert(0, str(Path(__file__).parent))
    from test_train import synthetic

    path = tmp_path_factory.mktemp("faults") / "data"
    save_trajectories(path, synthetic(n=12, L=16))
    return path


TRAIN = ("--preset", "tiny", "--steps", "12", "--batch-size", "4", "--threads", "1", "--device", "cpu",
         "--no-progress")


def _log(run_dir: Path) -> list[dict]:
    return [{k: v for k, v in json.loads(l).items() if k != "elapsed_s"}
            for l in (run_dir / "log.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def uninterrupted(train_data, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("faults") / "run"
    assert run("train", train_data, "--out", out, *TRAIN).returncode == 0
    return out


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [("TERM", 143), ("INT", 130)])
def test_signal_during_train_saves_the_step_and_resume_is_bitwise_equal(train_data, uninterrupted, tmp_path,
                                                                       sig, code):
    from motioncomp.diffusion.checkpoint import load_train_state

    out = tmp_path / "run"
    p = run("train", train_data, "--out", out, *TRAIN, fault=f"train:step@7!{sig}")
    assert p.returncode == code and "Traceback" not in p.stderr, p.stderr
    assert "step 7" in p.stderr and "--resume" in p.stderr
    assert load_train_state(out)["step"] == 7  # saved at the step it stopped, not at the last save_every
    assert json.loads((out / "config.json").read_text())["step"] == 7
    p = run("train", train_data, "--out", out, *TRAIN, "--resume")
    assert p.returncode == 0, p.stderr
    assert (out / "model.safetensors").read_bytes() == (uninterrupted / "model.safetensors").read_bytes()
    assert _log(out) == _log(uninterrupted)


@pytest.mark.slow
def test_kill_mid_checkpoint_leaves_a_temp_that_resume_removes(train_data, uninterrupted, tmp_path):
    out = tmp_path / "run"
    p = run("train", train_data, "--out", out, *TRAIN, fault="atomic:model.safetensors@2")  # the last save
    assert p.returncode == -signal.SIGKILL
    assert list(out.glob(".model.safetensors.*.tmp"))  # and train_state.pt is at step 12, the weights at 0
    p = run("train", train_data, "--out", out, *TRAIN, "--resume")
    assert p.returncode == 0, p.stderr
    assert not list(out.glob(".*.tmp"))
    assert (out / "model.safetensors").read_bytes() == (uninterrupted / "model.safetensors").read_bytes()


@pytest.mark.slow
def test_recorded_device_is_the_one_used(uninterrupted):
    assert json.loads((uninterrupted / "config.json").read_text())["train"]["device"] == "cpu"


@pytest.mark.slow
def test_resume_at_the_requested_step_says_so(train_data, uninterrupted):
    p = run("train", train_data, "--out", uninterrupted, *TRAIN, "--resume")
    assert p.returncode == 0 and "already at step 12" in p.stdout, (p.stdout, p.stderr)


def _results(out: Path) -> dict:
    doc = json.loads((out / "results.json").read_text())
    drop = {"timings", "total_s", "machine", "machine_info"}
    doc["meta"] = {k: v for k, v in doc["meta"].items() if k not in drop}
    return doc


# The smoke preset's toy2d experiment with one sampler: the cheapest whole pipeline (stages, evaluation, report).
REPRODUCE = """
import dataclasses, sys
from motioncomp.cli.main import main
from motioncomp.study import presets, reproduce
presets.PRESETS["faults"] = dataclasses.replace(presets.PRESETS["smoke"], name="faults", samplers=("ddpm",))
try:
    reproduce.reproduce(preset="faults", out=sys.argv[1], only="toy2d", device="cpu", progress=False, threads=1)
except KeyboardInterrupt:
    sys.exit(130)
"""


def _reproduce(out: Path, fault: str | None = None) -> int:
    env = {**ENV, **({"MOTIONCOMP_FAULT": fault} if fault else {})}
    return subprocess.run([sys.executable, "-c", REPRODUCE, str(out)], env=env, timeout=600,
                          capture_output=True).returncode


@pytest.mark.slow
def test_interrupted_reproduce_then_rerun_gives_the_same_results(tmp_path):
    """Killed inside its first stage (its samples computed, not yet written), then rerun: the uninterrupted results."""
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert _reproduce(whole) == 0
    assert _reproduce(cut, "atomic:samples.npz@1") == -signal.SIGKILL and not (cut / "results.json").exists()
    assert list(cut.rglob(".samples.npz.*.tmp")) and list(cut.rglob(".pending.json"))  # it stopped mid-stage
    assert _reproduce(cut) == 0
    assert _results(cut) == _results(whole)


def _wait_stopped(p: subprocess.Popen, timeout: float = 180) -> None:
    """Until ``p`` has paused itself at its fault point (SIGSTOP: state T)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert p.poll() is None, p.communicate()
        state = Path(f"/proc/{p.pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        if state in ("T", "t"):
            return
        time.sleep(0.05)
    raise AssertionError("the first process never reached its fault point")


def _concurrent_args(command: str, train_data: Path, run_dir: Path, out: Path) -> list:
    return {"export": ["export", train_data, "--out", out],
            "compose": ["compose", run_dir, run_dir, "--n", "2", "--sampler", "ddim", "--steps", "2", "--device", "cpu",
                        "--out", out, "--no-progress"],
            "train": ["train", train_data, "--out", out, *TRAIN]}[command]


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("command, name", [("export", "lerobot"), ("compose", "c.npz"), ("train", "run")])
def test_a_second_writer_of_the_same_output_is_refused_naming_the_first(train_data, uninterrupted, tmp_path,
                                                                        command, name):
    """The first process pauses right after claiming its output; the second, same --out, fails at once, writing nothing."""
    out = tmp_path / name
    args = [str(a) for a in _concurrent_args(command, train_data, uninterrupted, out)]
    first = subprocess.Popen([*EXE, *args], env={**ENV, "MOTIONCOMP_FAULT": f"claim:{name}!STOP"},
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_stopped(first)
        second = run(*args)
        lines = second.stderr.strip().splitlines()
        assert second.returncode == 2 and len(lines) == 1, second.stderr
        assert f"--out {out} is being written by process {first.pid} (started " in lines[0], lines[0]
        assert not out.exists()  # the second wrote nothing; the first has not written yet
    finally:
        os.kill(first.pid, signal.SIGCONT)
    _, err = first.communicate(timeout=600)
    assert first.returncode == 0, err
    assert not list(tmp_path.glob(".*.lock"))  # released
    if command != "train":
        assert len(load_trajectories(out)) == (2 if command == "compose" else len(load_trajectories(train_data)))
    else:
        assert json.loads((out / "config.json").read_text())["step"] == 12


def _stale_args(kind: str, run_dir: Path, tmp_path: Path) -> tuple[list, str]:
    """A command writing ``kind``'s output, and the fault point that kills it with its temporary in place."""
    src = tmp_path / "src.npz"
    save_trajectories(src, _small_set("reach+x", 0))
    return {"npz": (["sample", run_dir, "--n", "2", "--sampler", "ddim", "--steps", "2", "--device", "cpu",
                     "--out", tmp_path / "x.npz", "--no-progress"], "atomic:x.npz"),
            "export": (["export", src, "--out", tmp_path / "lerobot", "--fps", "10"], "atomic-dir:lerobot"),
            "video": (["execute", src, "--out", tmp_path / "e.npz", "--video", tmp_path / "v.mp4", "--video-count",
                       "1", "--no-progress", "--overwrite"], "atomic:v.mp4")}[kind]


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["npz", "export", "video"])
def test_the_next_write_removes_a_killed_writers_temporaries(uninterrupted, tmp_path, kind):
    args, fault = _stale_args(kind, uninterrupted, tmp_path)
    p = run(*args, fault=fault)
    assert p.returncode == -signal.SIGKILL, p.stderr
    temps = [t for t in tmp_path.glob(".*") if not t.name.endswith(".lock")]
    assert len(temps) == 1, temps  # the killed writer's temporary (a file, or an export's directory)
    assert list(tmp_path.glob(".*.lock"))  # the dead process's claim, stale
    p = run(*args)
    assert p.returncode == 0, p.stderr  # the stale claim is taken over
    assert not temps[0].exists() and not list(tmp_path.glob(".*"))


def test_stale_temporaries_of_a_live_writer_are_kept(tmp_path):
    from motioncomp.runtime.files import remove_stale_temporaries

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    mine = tmp_path / f".x.npz.{os.getpid()}.abc123.tmp"
    gone = tmp_path / f".x.npz.{dead.pid}.abc123.tmp"
    old = tmp_path / ".x.npz.k3j_9ab2.tmp"  # a name from before temps carried the pid
    other = tmp_path / f".x.npz.y.npz.{dead.pid}.abc123.tmp"  # the temp of another output, x.npz.y.npz
    folder = tmp_path / f".x.npz.{dead.pid}.abc123.old"
    for path in (mine, gone, old, other):
        path.write_text("t")
    folder.mkdir()
    assert sorted(remove_stale_temporaries(tmp_path, ("x.npz",))) == sorted([gone, old, folder])
    assert mine.exists() and other.exists()


def test_a_claim_is_exclusive_under_any_spelling_and_released(tmp_path):
    from motioncomp.runtime.claims import claim

    out = tmp_path / "new" / "x.npz"
    with claim(out):
        assert json.loads((tmp_path / "new" / ".x.npz.lock").read_text())["pid"] == os.getpid()
        with pytest.raises(MotioncompError, match=f"--out .* is being written by process {os.getpid()} "):
            with claim(tmp_path / "new" / ".." / "new" / "x.npz"):
                pass
    assert not (tmp_path / "new").exists()  # made for the lock file, left empty: removed again
    (tmp_path / ".y.npz.lock").write_text(json.dumps({"pid": 999999, "host": "h", "started": 0}))  # holder gone
    with claim(tmp_path / "y.npz") as lock:
        assert json.loads(lock.read_text())["pid"] == os.getpid()  # taken over
    assert not list(tmp_path.iterdir())
