"""The local executor's lanes: stages side by side in forked processes, their failures, deaths and Ctrl-C."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_helpers import default_sigint

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.cache import PENDING_FILE, STAGE_FILE, Pipeline, Stage
from motioncomp.study.executors import LocalExecutor, make_executor
from motioncomp.study.lanes import ForkLanes, default_jobs

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="lanes fork (Linux only)")


def _stage(key, deps=(), fail=False, sleep=0.0, die=False):
    def run(ctx):
        time.sleep(sleep)
        if die:
            os.kill(os.getpid(), signal.SIGKILL)
        if fail:
            raise ValueError(f"{key} is broken\nsecond line")
        (ctx.dir / "out.txt").write_text(key + "".join(ctx.summary(d)["v"] for d in deps))
        return {"v": key, "pid": os.getpid()}

    return Stage(key, f"make {key}", {"key": key}, run, deps=tuple(deps))


def _plan(root, **b):
    p = Pipeline(root, progress=False, log=lambda s: None)
    for st in (_stage("a", sleep=1.0), _stage("b", sleep=1.0, **b), _stage("c", ("b",)), _stage("d", ("a",))):
        p.add(st)
    return p


def _span(root: Path, key: str) -> tuple[float, float]:
    rec = json.loads((root / key / STAGE_FILE).read_text())
    return rec["started_at"], rec["started_at"] + rec["seconds"]


def test_two_lanes_run_independent_stages_at_once_with_the_in_order_outputs(tmp_path):
    records = _plan(tmp_path / "lanes").run(executor=LocalExecutor(jobs=2))
    in_order = _plan(tmp_path / "order").run(executor=LocalExecutor())
    assert list(records) == ["a", "b", "c", "d"]
    for key in records:
        assert (tmp_path / "lanes" / key / "out.txt").read_text() == (tmp_path / "order" / key / "out.txt").read_text()
        assert records[key]["summary"]["v"] == in_order[key]["summary"]["v"]
    (a0, a1), (b0, b1) = _span(tmp_path / "lanes", "a"), _span(tmp_path / "lanes", "b")
    assert min(a1, b1) - max(a0, b0) > 0.5  # a and b (1 s each) ran side by side
    assert {records[k]["summary"]["pid"] for k in records}.isdisjoint({os.getpid()})  # each in a child
    assert in_order["a"]["summary"]["pid"] == os.getpid()
    again = _plan(tmp_path / "lanes")
    again.run(executor=LocalExecutor(jobs=2))
    assert set(again.status.values()) == {"reused"}


def test_a_failed_stage_blocks_its_dependents_only_and_a_rerun_continues(tmp_path):
    p = _plan(tmp_path, fail=True)
    failure = r"1 stage\(s\) failed \('make b': ValueError: b is broken\); 1 stage\(s\) depending on them did not run"
    with pytest.raises(MotioncompError, match=failure):
        p.run(executor=LocalExecutor(jobs=2))
    assert p.status == {"a": "ran", "d": "ran", "b": "failed"}
    assert (tmp_path / "b" / PENDING_FILE).is_file() and not (tmp_path / "c").exists()
    again = _plan(tmp_path)
    again.run(executor=LocalExecutor(jobs=2))
    assert again.status == {"a": "reused", "b": "ran", "c": "ran", "d": "reused"}


def test_a_child_that_dies_is_named_with_its_exit_code(tmp_path):
    p = _plan(tmp_path, die=True)
    with pytest.raises(MotioncompError, match=r"'make b': its process died \(exit code -9"):
        p.run(executor=LocalExecutor(jobs=2))
    assert p.status["d"] == "ran" and not (tmp_path / "b" / STAGE_FILE).exists()


def test_every_stage_takes_one_lane():
    lanes = ForkLanes(jobs=2)
    assert lanes.fits("data/reach+x", []) and lanes.fits("data/reach+x", ["policies/a"])  # generation too
    assert not lanes.fits("policies/c", ["policies/a", "gt/b/draw0"])


def test_jobs_default_to_the_cores_on_a_cpu_and_one_elsewhere(monkeypatch):
    monkeypatch.setattr("motioncomp.study.lanes.usable_cores", lambda: 6)
    assert default_jobs("cpu") == 6 and default_jobs("cuda:0") == 1 and default_jobs("mps") == 1
    assert make_executor("local", device="cpu").jobs == 6
    assert make_executor("local", device="cpu", threads=2).jobs == 1  # --threads: one after another
    assert make_executor("local", device="cpu", jobs=3).jobs == 3
    with pytest.raises(MotioncompError, match="pass --jobs 1 with it"):
        make_executor("local", device="cpu", jobs=2, threads=2)
    with pytest.raises(MotioncompError, match="--jobs must be > 0"):
        make_executor("local", jobs=0)
    with pytest.raises(MotioncompError, match="--jobs needs --executor local"):
        make_executor("ray", jobs=2)


STEPS = 3000  # a few seconds of smoke training a skill: the interrupt lands inside both trainings


def _train_many(out: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "motioncomp.cli.main", "train-many", "reach+x", "reach+y", "--preset", "smoke",
           "--steps", str(STEPS), "--out", str(out), "--no-progress", "--device", "cpu", "--jobs", "2"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=default_sigint)


@pytest.mark.slow
def test_ctrl_c_saves_both_side_by_side_trainings_and_the_rerun_resumes_them(tmp_path):
    out = tmp_path / "lib"
    proc = _train_many(out)
    logs = [out / "policies" / s / "log.jsonl" for s in ("reach+x", "reach+y")]
    deadline = time.time() + 120
    while not all(f.is_file() and f.read_text() for f in logs) and time.time() < deadline:  # both are training
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGINT)  # the terminal's Ctrl-C reaches the whole process group
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0 and "Traceback" not in err and "interrupted" in err, err
    for f in logs:
        step = json.loads((f.parent / "config.json").read_text())["step"]
        assert 0 < step < STEPS and (f.parent / PENDING_FILE).is_file()  # saved where it stopped, still pending
    again = _train_many(out)
    _, err = again.communicate(timeout=300)
    assert again.returncode == 0, err
    assert err.count("(resuming)") == 2
    for f in logs:
        steps = [json.loads(line)["step"] for line in f.read_text().splitlines()]
        assert steps == sorted(set(steps)) and steps[-1] == STEPS  # one log, no step twice
        assert json.loads((f.parent / STAGE_FILE).read_text())["summary"]["step"] == STEPS


def test_the_scheduler_starts_training_inputs_then_trainings_then_the_costliest():
    from motioncomp.study.scheduler import _priority

    p = Pipeline(Path("/nonexistent"), progress=False, log=lambda s: None)
    for st in (_stage("cheap"), Stage("big", "big", {}, lambda ctx: {}, meta={"cost": 50}),
               Stage("mid", "mid", {}, lambda ctx: {}, meta={"cost": 5}), _stage("data/x"),
               Stage("policies/x", "train x", {}, lambda ctx: {}, deps=("data/x",), resumable=True)):
        p.add(st)
    assert sorted(p.stages, key=_priority(p, list(p.stages))) == ["data/x", "policies/x", "big", "mid", "cheap"]


def test_a_lane_runs_its_native_thread_pools_at_one_thread(tmp_path):
    def run(ctx):
        import threadpoolctl
        import torch

        return {"pools": sorted({p["num_threads"] for p in threadpoolctl.threadpool_info()}),
                "torch": torch.get_num_threads()}

    p = Pipeline(tmp_path, progress=False, log=lambda s: None)
    p.add(Stage("a", "a", {}, run))
    summary = p.run(executor=LocalExecutor(jobs=2))["a"]["summary"]
    assert summary == {"pools": [1], "torch": 1}  # two OpenBLAS threads in each of two lanes ran 8x slower
