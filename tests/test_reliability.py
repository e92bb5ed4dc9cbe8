"""Issue 36 through the console entry point and the library: file readers with size limits fed random bytes and
random JSON, exports that replace only our own exports, ROS 2 topic names, diverged and interrupted runs, timing at
the limits, train-many with bare dataset names, and the scene flags of plot and evaluate."""

from __future__ import annotations

import importlib
import json
import os
import random
import shutil
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import run_cli

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import MIB, parse_json, read_bytes_limited, read_text_limited


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A dataset of 4 reach+x demonstrations (L = 16) and a run trained 2 steps on it."""
    from motioncomp.data.generate import generate_demonstrations
    from motioncomp.diffusion.train import TrainConfig, train_policy
    from motioncomp.trajectories import save_trajectories

    root = tmp_path_factory.mktemp("reliability")
    save_trajectories(root / "data", generate_demonstrations("reach+x", 4, seed=0, horizon=16, dt=0.1, progress=False))
    train_policy(root / "data", root / "run", TrainConfig(preset="tiny", steps=2, threads=1, device="cpu"),
                 progress=False)
    return root


def _one_line_error(call) -> str:
    with pytest.raises(MotioncompError) as e:
        call()
    message = str(e.value)
    assert "\n" not in message and len(message) < 400, message
    return message


def _random_documents(seed: int = 0, n: int = 40) -> list[bytes]:
    """Random bytes, random JSON values (deep, wide, booleans, huge numbers) and truncated JSON."""
    rng = random.Random(seed)

    def value(depth: int):
        kind = rng.randrange(7 if depth < 6 else 4)
        if kind < 4:
            return [None, True, float(f"{rng.random()}e{rng.randrange(-5, 400)}"), "é\u0000x" * rng.randrange(3)][kind]
        if kind == 4:
            return [value(depth + 1) for _ in range(rng.randrange(4))]
        keys = ["format", "version", "obstacles", "weights", "policies", "model", "n", "q"]
        return {rng.choice(keys): value(depth + 1) for _ in range(rng.randrange(1 + 3 * (kind == 5)))}

    docs = [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200))) for _ in range(n // 2)]
    for _ in range(n // 2):
        text = json.dumps(value(0))
        docs.append((text if rng.random() < 0.8 else text[: rng.randrange(len(text) + 1)]).encode())
    return docs + [b"[" * 100_000 + b"]" * 100_000, b'{"n": ' + b"9" * 5000 + b"}", b"\xef\xbb\xbf{}", b"NaN"]


def test_every_reader_gives_random_bytes_and_random_json_a_one_line_error(small, tmp_path):
    """Scene files, FIT.json, a dataset's meta.json and a run's config.json: MotioncompError, never another error."""
    from motioncomp.diffusion.run_config import read_config
    from motioncomp.fit.policies import weights_from_fit
    from motioncomp.scene import load_scene
    from motioncomp.trajectories import load_trajectories

    data, run = tmp_path / "data", tmp_path / "run"
    shutil.copytree(small / "data", data)
    shutil.copytree(small / "run", run)
    for i, doc in enumerate(_random_documents()):
        path = tmp_path / f"doc{i}.json"
        path.write_bytes(doc)
        (data / "meta.json").write_bytes(doc)
        (run / "config.json").write_bytes(doc)
        for call in (lambda: load_scene(path), lambda: weights_from_fit(path, [run, run]),
                     lambda: load_trajectories(data), lambda: read_config(run)):
            _one_line_error(call)


@pytest.mark.slow
def test_lerobot_info_json_fuzzed_key_by_key_gives_one_line_errors(small, tmp_path):
    """The LeRobot reader behind plot/evaluate/train: random documents as info.json, and every key of a good one
    (and of its state feature) set to values of the wrong kind, with and without motioncomp.json."""
    from motioncomp.export.lerobot import write_lerobot
    from motioncomp.trajectories import load_trajectories

    write_lerobot(load_trajectories(small / "data"), tmp_path / "lr")
    shutil.copytree(tmp_path / "lr", tmp_path / "bare")
    (tmp_path / "bare" / "meta" / "motioncomp.json").unlink()
    info = json.loads((tmp_path / "lr" / "meta" / "info.json").read_text())
    wrong = [None, True, -1, float("inf"), "x", [], {}, [[7]], {"shape": "7"}]
    docs = [json.dumps({**info, key: v}) for key in info for v in wrong]
    docs += [json.dumps({**info, "features": {**info["features"], "observation.state": {
        **info["features"]["observation.state"], key: v}}}) for key in info["features"]["observation.state"] for v in wrong]
    for doc in docs + [d.decode("latin-1") for d in _random_documents(1, 10)]:
        for root in (tmp_path / "lr", tmp_path / "bare"):
            (root / "meta" / "info.json").write_text(doc)
            try:
                load_trajectories(root)  # some edits are harmless (a task count, the robot type)
            except MotioncompError as e:
                assert "\n" not in str(e)


def test_read_bytes_limited_refuses_what_is_not_a_small_regular_file(tmp_path):
    (tmp_path / "ok.txt").write_bytes(b"abc")
    assert read_bytes_limited(tmp_path / "ok.txt", 3, "note") == b"abc"
    assert read_text_limited(tmp_path / "ok.txt", 3, "note") == "abc"
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "loop").symlink_to(tmp_path / "loop")
    with open(tmp_path / "sparse", "wb") as fh:
        fh.truncate(5 * MIB)
    (tmp_path / "latin1").write_bytes("é".encode("latin-1"))
    for path, limit, needle in ((tmp_path / "ok.txt", 2, "note"), ("/dev/zero", MIB, "character device"),
                                (tmp_path / "fifo", MIB, "is a FIFO"), (tmp_path / "loop", MIB, "symbolic links"),
                                (tmp_path / "sparse", 4 * MIB, "5.0 MiB, over the 4 MiB limit"),
                                (tmp_path, MIB, "is a directory"), (tmp_path / "none", MIB, "note not found")):
        assert needle in _one_line_error(lambda: read_bytes_limited(Path(path), limit, "note"))
    assert "not UTF-8" in _one_line_error(lambda: read_text_limited(tmp_path / "latin1", 10, "note"))
    assert "nested too deeply" in _one_line_error(lambda: parse_json("[" * 100_000, "doc"))
    assert parse_json('{"r": Infinity}', "doc") == {"r": float("inf")}  # reported as inf, not as NaN


def test_scene_booleans_are_not_numbers_and_infinity_is_reported_as_such():
    from motioncomp.scene import scene_from_dict

    base = {"format": "motioncomp-scene", "version": 1}
    sphere = {"type": "sphere", "center": [0.5, 0, 0.5], "radius": 1}
    assert scene_from_dict({**base, "obstacles": [sphere]}).obstacles[0].radius == 1.0  # an integer is a number
    for doc, needle in (({**base, "version": True}, "unsupported scene version True"),
                        ({**base, "obstacles": [{**sphere, "radius": True}]}, "radius must be a number, got true"),
                        ({**base, "obstacles": [{**sphere, "radius": float("inf")}]}, "got inf"),
                        ({**base, "table": {"height": True}}, "table height must be a number, got true")):
        assert needle in _one_line_error(lambda: scene_from_dict(doc))


@pytest.mark.slow
def test_timed_exports_replace_our_exports_and_nothing_else(small, tmp_path, capsys):
    data = small / "data"
    for fmt, suffix in (("csv", ".csv"), ("npz", ".npz"), ("ros2", ".mcap")):
        ours = tmp_path / f"ours{suffix}"
        assert run_cli(["export", str(data), "--format", fmt, "--out", str(ours)], capsys)[0] == 0
        ours.write_bytes(ours.read_bytes())  # same bytes, newer file: still recognised by its marker
        first = ours.read_bytes()
        code, cap = run_cli(["export", str(data), "--format", fmt, "--out", str(ours), "--overwrite"], capsys)
        assert code == 0 and ours.read_bytes() == first, cap.err
        theirs = tmp_path / f"theirs{suffix}"
        for content in (b"episode,t,q1\n0,0,0\n", b"\x89MCAP0\r\nnot ours", (small / "data" / "episodes.npz").read_bytes()):
            theirs.write_bytes(content)
            code, cap = run_cli(["export", str(data), "--format", fmt, "--out", str(theirs), "--overwrite"], capsys)
            assert code == 2 and f"is not a motioncomp {fmt} export; not replacing it" in cap.err, cap.err
            assert theirs.read_bytes() == content


def test_topics_follow_the_ros2_name_rules(small, tmp_path, capsys):
    from motioncomp.export.ros2 import check_topic

    for good in ("/fr3_arm_controller/joint_trajectory", "/a", "/_x/y2"):
        assert check_topic(good) == good
    for bad in ("", "/", "/a//b", "/a/", "a/b", "/bé", "/a b", "/9x", "/a/~b"):
        code, cap = run_cli(["export", str(small / "data"), "--format", "ros2", "--out", str(tmp_path / "b.mcap"),
                             "--topic", bad], capsys)
        assert code == 2 and "is not a valid ROS 2 topic name" in cap.err and not (tmp_path / "b.mcap").exists()


def test_a_diverged_run_is_refused_and_an_interrupted_one_warns(small, tmp_path, capsys, monkeypatch):
    from motioncomp.diffusion.train import TrainConfig, train_policy
    from motioncomp.runtime import faults

    cfg = dict(preset="tiny", threads=1, device="cpu", log_every=1)
    with pytest.raises(MotioncompError, match="training diverged at step 2: loss nan"):
        train_policy(small / "data", tmp_path / "div", TrainConfig(steps=3, lr=1e30, **cfg), progress=False)
    assert (tmp_path / "div" / "model.safetensors").exists()  # the weights are kept, and refused:
    for argv in (["sample", str(tmp_path / "div")], ["compose", str(small / "run"), str(tmp_path / "div")]):
        code, cap = run_cli([*argv, "--n", "2", "--out", str(tmp_path / "s.npz"), "--no-progress"], capsys)
        assert code == 2 and "training diverged at step 2: loss nan; its weights are not used" in cap.err
    assert not (tmp_path / "s.npz").exists()
    monkeypatch.setattr(faults, "_hits", {})
    monkeypatch.setenv(faults.ENV, "train:step@1!INT")
    with pytest.raises(BaseException):  # KeyboardInterrupt after the run is saved at step 1
        train_policy(small / "data", tmp_path / "cut", TrainConfig(steps=3, **cfg), progress=False)
    monkeypatch.delenv(faults.ENV)
    code, cap = run_cli(["sample", str(tmp_path / "cut"), "--n", "2", "--sampler", "ddim", "--steps", "2",
                         "--out", str(tmp_path / "s.npz"), "--no-progress"], capsys)
    assert code == 0 and "warning: " in cap.err and "interrupted at step 1 of 3" in cap.err, cap.err


def test_paths_at_the_limits_are_timed_not_refused(monkeypatch, capfd):
    """A 1 rad step, a zigzag and a barely moving path are timed within the limits; without the retiming the
    zigzag's stream overshoots them (so the retiming is what this checks); toppra prints nothing."""
    from motioncomp.commands.exports import limit_violation, time_set
    from motioncomp.robot.fr3 import home_qpos
    from motioncomp.robot.limits import fr3_limits

    q0, limits = home_qpos(), fr3_limits()
    step, zig, tiny = (np.repeat(q0[None], 65, 0) for _ in range(3))
    step[33:, 0] += 1.0
    zig[1::2, 1] += 0.1
    tiny = tiny + 1e-5 * np.linspace(0, 1, 65)[:, None]
    timed, skipped = time_set(np.stack([step, zig, tiny]), 1.0, 1e-3, limits)
    assert skipped == {} and [i for i, _ in timed] == [0, 1, 2]
    assert all(limit_violation(s, limits, 1e-3) is None for _, s in timed)
    assert capfd.readouterr().err == ""
    monkeypatch.setattr(importlib.import_module("motioncomp.execution.reference"), "RETIMINGS", 0)
    assert "acceleration" in time_set(zig[None], 1.0, 1e-3, limits)[1][0]


def test_a_path_toppra_cannot_time_is_tried_once_more_slower(monkeypatch):
    """Where toppra's LP fails at the asked speed, reference() asks once more 1% slower before giving up."""
    from motioncomp.robot.fr3 import home_qpos
    from motioncomp.robot.limits import fr3_limits

    ref = importlib.import_module("motioncomp.execution.reference")
    real, speeds = ref.optimal_timing, []

    def flaky(path, limits, **kw):
        speeds.append(float(limits.velocity[0] / fr3_limits().velocity[0]))
        if len(speeds) == 1 or fails_always:
            raise MotioncompError("toppra found no feasible timing for the path under the given limits")
        return real(path, limits, **kw)

    monkeypatch.setattr(ref, "optimal_timing", flaky)
    path = home_qpos() + np.linspace(0, 0.3, 17)[:, None]
    fails_always = False
    stream, _ = ref.reference(path, fr3_limits(), 1.0)
    assert speeds == pytest.approx([1.0, 0.99]) and stream.duration > 0
    fails_always, speeds[:] = True, []
    with pytest.raises(MotioncompError, match="toppra found no feasible timing"):
        ref.reference(path, fr3_limits(), 1.0)
    assert speeds == pytest.approx([1.0, 0.99])


@pytest.mark.slow
def test_generated_reaches_export_at_speed_1(tmp_path, monkeypatch, capsys):
    """Generated reach+x demonstrations (default horizon) overshot joint 4's velocity limit by parts per million
    before the retiming ("velocity 2.62 rad/s over joint 4's limit 2.62"); now they export at speed 1."""
    from motioncomp.commands.exports import time_set
    from motioncomp.data.generate import generate_demonstrations
    from motioncomp.trajectories import save_trajectories

    ts = generate_demonstrations("reach+x", 3, seed=0, progress=False)
    save_trajectories(tmp_path / "reach", ts)
    code, cap = run_cli(["export", str(tmp_path / "reach"), "--format", "csv", "--out", str(tmp_path / "r.csv")], capsys)
    assert code == 0 and "wrote 3 timed trajectories" in cap.out and cap.err == "", cap.err
    monkeypatch.setattr(importlib.import_module("motioncomp.execution.reference"), "RETIMINGS", 0)
    assert "over joint 4's limit" in time_set(ts.q)[1][0]


def test_train_many_takes_bare_dataset_names(small, tmp_path, monkeypatch):
    from motioncomp.study.skills import check_train_many, skill_sources

    monkeypatch.chdir(tmp_path)
    shutil.copytree(small / "data", "data_a")
    shutil.copytree(small / "data", "data_b")
    assert set(skill_sources(["data_a", "data_b", "./data_a", "reach+x"])) == {"data_a", "data_b"}
    check_train_many(["data_a", "data_b"], Path("lib"))
    assert "inside the input SPEC data_a" in _one_line_error(lambda: check_train_many(["data_a"], Path("data_a/lib")))


@pytest.mark.slow
def test_plot_and_evaluate_use_the_scene_flags(small, tmp_path, capsys):
    data, args = str(small / "data"), ["--obstacle", "sphere:0.5,0,0.5,0.05", "--table", "0.0"]
    plain, scened = tmp_path / "plain.png", tmp_path / "scene.png"
    assert run_cli(["plot", data, "--out", str(plain)], capsys)[0] == 0
    assert run_cli(["plot", data, "--out", str(scened), *args], capsys)[0] == 0
    assert plain.read_bytes() != scened.read_bytes()
    code, cap = run_cli(["evaluate", data, data, "--duration-paths", "0", "--json", str(tmp_path / "e.json"), *args],
                        capsys)
    scene = json.loads((tmp_path / "e.json").read_text())["scene"]
    assert code == 0 and "a: in a scene of 1 obstacle(s) and a table, collision rate" in cap.out
    assert scene["a"] == scene["b"] and scene["a"]["obstacles"] == 1 and 0 <= scene["a"]["collision_rate"] <= 1
