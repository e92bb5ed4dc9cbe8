"""The stage pipeline's executors: local and Ray, failures, a killed worker, the skill library, plan-only sizing.

The Ray tests share one local Ray of two CPUs (module fixture) and skip when ray is absent.
"""

import json
import os
import signal
import socket
import sys
import threading
import time
from pathlib import Path

import pytest

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.cache import LOG_FILE, PENDING_FILE, STAGE_FILE, Pipeline, Stage
from motioncomp.study.executors import LocalExecutor, RayExecutor, make_executor, one_line, stage_resources
from motioncomp.study.raycluster import check_shared, probe_address
from motioncomp.study.sizing import greedy_makespan, plan_times, scaling_table


def _stage(key, deps=(), fail=False, resumable=False):
    def run(ctx):
        if fail:
            raise ValueError(f"{key} is broken\nsecond line")
        (ctx.dir / "out.txt").write_text(key + "".join(ctx.summary(d)["v"] for d in deps))
        return {"v": key}

    return Stage(key, f"make {key}", {"key": key}, run, deps=tuple(deps), resumable=resumable)


def _plan(root, fail_b=False):
    p = Pipeline(root, progress=False, log=lambda s: None)
    for st in (_stage("a"), _stage("b", fail=fail_b), _stage("c", ("b",)), _stage("d", ("a",))):
        p.add(st)
    return p


def _fake_times(root: Path, pipeline: Pipeline, seconds: dict[str, float]) -> None:
    for key, s in seconds.items():
        (root / key).mkdir(parents=True, exist_ok=True)
        (root / key / STAGE_FILE).write_text(json.dumps({"seconds": s}))


def test_local_executor_is_the_pipelines_own_order(tmp_path):
    p = _plan(tmp_path / "x")
    records = p.run(executor=LocalExecutor())
    assert list(records) == ["a", "b", "c", "d"]
    assert (tmp_path / "x" / "c" / "out.txt").read_text() == "cb" and p.status["d"] == "ran"
    assert _plan(tmp_path / "x").run(executor=None) and all(
        json.loads(line)["status"] != "failed" for line in (tmp_path / "x" / LOG_FILE).read_text().splitlines())


def test_resources_by_kind_and_one_line_errors():
    train, gen, other = _stage("policies/a", resumable=True), _stage("gt/a/draw0"), _stage("samples/a/ddpm")
    assert stage_resources(train, "cuda:0", 3, 2) == ({"num_cpus": 1, "num_gpus": 1}, 1)
    assert stage_resources(train, "cpu", 3, 2) == ({"num_cpus": 3}, 3)
    assert stage_resources(gen, "cpu", 3, 2) == ({"num_cpus": 2}, 1)
    assert stage_resources(other, "cuda", 3, 2) == ({"num_cpus": 1, "num_gpus": 0.25}, 1)  # runs a policy
    assert stage_resources(other, "cpu", 3, 2) == ({"num_cpus": 1}, 1)
    assert stage_resources(_stage("results/table1"), "cuda", 3, 2) == ({"num_cpus": 1}, 1)
    assert one_line(ValueError("bad\nmore")) == "ValueError: bad"
    assert one_line(MotioncompError("short")) == "short"
    with pytest.raises(MotioncompError, match="unknown executor 'dask'"):
        make_executor("dask")
    with pytest.raises(MotioncompError, match="--address needs --executor ray"):
        make_executor("local", address="127.0.0.1:6379")


def test_critical_path_and_scaling_bounds(tmp_path):
    # a(4) -> d(1); b(2) -> c(5): the critical path is b, c (7 s) of 12 s in all.
    p = _plan(tmp_path)
    _fake_times(tmp_path, p, {"a": 4.0, "b": 2.0, "c": 5.0, "d": 1.0})
    times = plan_times(p, ["c", "d"])
    assert times.path == ("b", "c") and times.critical == 7.0 and times.total == 12.0 and not times.missing
    rows = {r["workers"]: r for r in scaling_table(times, (1, 2, 4))}
    assert rows[1]["bound_s"] == 12.0 and rows[2]["bound_s"] == 7.0 and rows[4]["bound_speedup"] == 12 / 7
    # Two workers: a, b start at 0; b ends at 2, c runs 2-7; d runs 4-5: the bound is reached.
    assert greedy_makespan(times, 2) == 7.0 and greedy_makespan(times, 1) == 12.0
    (tmp_path / "d" / STAGE_FILE).unlink()
    assert plan_times(p, ["c", "d"]).missing == ("d",)


def test_shared_storage_check_names_the_blind_nodes(tmp_path):
    seen = lambda node, path: Path(path).read_text()
    check_shared(tmp_path / "run", ["n1", "n2"], seen)
    blind = lambda node, path: Path(path).read_text() if node == "n1" else None
    with pytest.raises(MotioncompError, match="is not shared: 1 of 2 Ray nodes .*n2"):
        check_shared(tmp_path / "run", ["n1", "n2"], blind)
    assert list((tmp_path / "run").iterdir()) == []  # the token is removed either way


def test_unreachable_address_fails_fast_in_one_line():
    with socket.socket() as s:  # a port nobody listens on: bind, then close
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.perf_counter()
    with pytest.raises(MotioncompError, match=f"cannot reach a Ray cluster at 127.0.0.1:{port}"):
        probe_address(f"127.0.0.1:{port}")
    assert time.perf_counter() - t0 < 30
    with pytest.raises(MotioncompError, match="--address must be host:port"):
        probe_address("nowhere")


def test_missing_ray_names_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(MotioncompError, match=r"install the ray extra: pip install -e '\.\[ray\]'"), \
            make_executor("ray", root=tmp_path):
        pass


@pytest.fixture(scope="module")
def local_ray():
    ray = pytest.importorskip("ray", reason="ray is not installed (pip install -e '.[ray]')")
    from motioncomp.study.raycluster import start_ray

    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers cannot import the test module
    started = start_ray(cpus=2)
    yield ray
    if started:
        ray.shutdown()


@pytest.mark.slow
def test_ray_failure_is_reported_the_rest_finishes_and_a_rerun_continues(local_ray, tmp_path):
    p = _plan(tmp_path, fail_b=True)
    failure = r"1 stage\(s\) failed \('make b': ValueError: b is broken\); 1 stage\(s\) depending on them did not run"
    with pytest.raises(MotioncompError, match=failure), RayExecutor() as ex:
        p.run(executor=ex)
    assert p.status == {"a": "ran", "d": "ran", "b": "failed"}
    assert (tmp_path / "d" / "out.txt").read_text() == "da" and not (tmp_path / "c").exists()
    assert (tmp_path / "b" / PENDING_FILE).is_file() and not (tmp_path / "b" / STAGE_FILE).exists()
    again = _plan(tmp_path)  # fixed code, same configs: a and d come from the cache
    with RayExecutor() as ex:
        again.run(executor=ex)
    assert again.status == {"a": "reused", "b": "ran", "c": "ran", "d": "reused"}
    assert (tmp_path / "c" / "out.txt").read_text() == "cb"


def _kill_when_training(root: Path, key: str, deadline: float) -> int:
    """SIGKILL the process named in ``key``'s pending file once it runs; returns its pid."""
    pending = root / key / PENDING_FILE
    while time.time() < deadline:
        try:
            pid = json.loads(pending.read_text())["pid"]
        except (OSError, ValueError, KeyError):
            time.sleep(0.2)
            continue
        time.sleep(0.5)  # inside the training loop
        os.kill(pid, signal.SIGKILL)
        return pid
    raise AssertionError(f"{key} never started")


def _skills(root, specs, steps):
    from motioncomp.study.skills import plan_skills

    p = Pipeline(root, progress=False, log=lambda s: None)
    keys = plan_skills(p, specs, "smoke", "cpu", steps)
    return p, keys


def _run_in_thread(pipeline: Pipeline) -> tuple[threading.Thread, list[str]]:
    """Run ``pipeline`` on Ray in a thread; the list receives the one-line error of the run."""
    errors: list[str] = []

    def run():
        try:
            with RayExecutor() as ex:
                pipeline.run(executor=ex)
        except MotioncompError as e:
            errors.append(str(e))

    thread = threading.Thread(target=run)
    thread.start()
    return thread, errors


@pytest.mark.slow
def test_killed_training_worker_leaves_no_record_and_the_rerun_completes(local_ray, tmp_path):
    p, keys = _skills(tmp_path, ["reach+x"], 400)
    key = keys["reach+x"]
    thread, errors = _run_in_thread(p)
    pid = _kill_when_training(tmp_path, key, time.time() + 120)
    thread.join(120)
    assert pid != os.getpid() and len(errors) == 1 and "'train reach+x': its Ray worker died" in errors[0]
    assert not (tmp_path / key / STAGE_FILE).exists() and (tmp_path / key / PENDING_FILE).is_file()
    again, _ = _skills(tmp_path, ["reach+x"], 400)
    with RayExecutor() as ex:
        again.run(executor=ex)
    assert again.status == {"data/reach+x": "reused", key: "ran"}
    rec = json.loads((tmp_path / key / STAGE_FILE).read_text())
    assert rec["summary"]["step"] == 400 and not (tmp_path / key / PENDING_FILE).exists()


def test_a_kill_between_the_first_state_and_its_weights_restarts_the_training(tmp_path):
    """A training killed right after its step-0 state but before its weights leaves a state alone beside a pending
    mark of the same hash: the rerun cannot resume it (no config to check it against) and trains from the start,
    to the same weights as an uninterrupted run."""
    p, keys = _skills(tmp_path / "a", ["reach+x"], 20)
    p.run()
    key = keys["reach+x"]
    clean = (tmp_path / "a" / key / "model.safetensors").read_bytes()
    d = tmp_path / "a" / key
    for name in (STAGE_FILE, "config.json", "model.safetensors", "log.jsonl"):
        (d / name).unlink()
    (d / PENDING_FILE).write_text(json.dumps({"hash": p.hash(key), "key": key, "pid": 0}))
    again, _ = _skills(tmp_path / "a", ["reach+x"], 20)
    again.run()
    assert again.status[key] == "ran" and json.loads((d / STAGE_FILE).read_text())["summary"]["step"] == 20
    assert (d / "model.safetensors").read_bytes() == clean and not (d / PENDING_FILE).exists()


def _overlap(root: Path, keys) -> float:
    """The longest time two of the stages ``keys`` ran at once (from their records)."""
    recs = [json.loads((root / k / STAGE_FILE).read_text()) for k in keys]
    spans = [(r["started_at"], r["started_at"] + r["seconds"]) for r in recs]
    return max((min(a[1], b[1]) - max(a[0], b[0]) for i, a in enumerate(spans) for b in spans[i + 1:]), default=0.0)


STEPS = 1000  # long enough that the kill lands inside circle-yz's training on a quiet machine (150 steps did not)


@pytest.mark.slow
def test_train_many_trains_three_skills_in_parallel_and_resumes(local_ray, tmp_path):
    from motioncomp.study.skills import train_many

    specs = ["reach+x", "reach+y", "circle-yz"]
    p, keys = _skills(tmp_path, specs, STEPS)
    thread, errors = _run_in_thread(p)
    _kill_when_training(tmp_path, keys["circle-yz"], time.time() + 180)
    thread.join(180)
    assert errors and "'train circle-yz': its Ray worker died" in errors[0]
    result = train_many(specs, tmp_path, preset="smoke", steps=STEPS, device="cpu", executor="ray", progress=False,
                        log=lambda s: None)
    assert result["stages"][keys["circle-yz"]] == "ran"
    assert sum(s == "reused" for s in result["stages"].values()) >= 4  # every dataset, and the first policies
    for spec in specs:
        rec = json.loads((tmp_path / keys[spec] / STAGE_FILE).read_text())
        assert rec["summary"]["step"] == STEPS and (tmp_path / keys[spec] / "model.safetensors").is_file()
    # Two CPUs: two stages of the first run (datasets, trainings) ran at the same time (one after the other they
    # would not overlap at all; a fast CPU finishes each smoke stage in about a second, so not by much more).
    assert _overlap(tmp_path, [*(f"data/{s}" for s in specs), keys["reach+x"], keys["reach+y"]]) > 0.25


@pytest.mark.slow
def test_train_many_takes_dataset_directories_keyed_on_their_content(tmp_path):
    from motioncomp.data.generate import generate_demonstrations
    from motioncomp.study.skills import train_many
    from motioncomp.trajectories import save_trajectories

    src = tmp_path / "teleop"
    save_trajectories(src, generate_demonstrations("reach+x", 8, seed=0, progress=False))
    lib = tmp_path / "lib"

    def run():
        return train_many([str(src), "reach+y"], lib, preset="smoke", steps=3, device="cpu", progress=False,
                          log=lambda s: None)

    first = run()
    assert set(first["runs"].values()) == {str(lib / "policies" / "teleop"), str(lib / "policies" / "reach+y")}
    assert (lib / "data" / "teleop" / "episodes.npz").read_bytes() == (src / "episodes.npz").read_bytes()
    assert (lib / "policies" / "teleop" / "model.safetensors").is_file()
    assert set(run()["stages"].values()) == {"reused"}
    save_trajectories(src, generate_demonstrations("reach+x", 8, seed=1, progress=False))  # new content
    again = run()["stages"]
    assert again == {"data/teleop": "ran", "policies/teleop": "ran", "data/reach+y": "reused",
                     "policies/reach+y": "reused"}
