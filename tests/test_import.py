"""``motioncomp import``: our own LeRobot export back within float32, CSV with irregular timestamps resampled exactly
on analytic motions (by time and by arc length), a LeRobot-layout dataset written with pyarrow alone, out-of-limit
episodes rejected and counted, and one-line errors (6-dof state, NaN or non-monotone times, missing state key)."""

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from cli_helpers import run_cli
from motioncomp.data.generate import generate_demonstrations
from motioncomp.diffusion.train import TrainConfig, train_policy
from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.limits import fr3_limits
from motioncomp.trajectories import load_trajectories, save_trajectories

A = home_qpos()
B = np.array([0.2, -0.1, 0.15, 0.1, -0.2, 0.1, 0.3])  # rad/s


def write_csv(path, episodes, header="episode,t,j1,j2,j3,j4,j5,j6,j7"):
    lines = [header] + [",".join([str(e), repr(float(ti))] + [repr(float(v)) for v in qi])
                        for e, (t, q) in enumerate(episodes) for ti, qi in zip(t, q)]
    path.write_text("\n".join(lines) + "\n")
    return path


def lerobot_by_pyarrow(root, q, t, key="observation.state", dof=7):
    """A LeRobot v3.0 dataset as LeRobot's docs lay it out, written with pyarrow only (not our exporter)."""
    n, k = q.shape[:2]
    vec = {"dtype": "float32", "shape": [dof], "names": [f"joint{j}" for j in range(dof)]}
    info = {"codebase_version": "v3.0", "robot_type": "fr3", "fps": 30, "total_episodes": n, "total_frames": n * k,
            "chunks_size": 1000, "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
            "features": {key: vec, "action": vec, **{c: {"dtype": d, "shape": [1], "names": None} for c, d in
                         (("timestamp", "float32"), ("frame_index", "int64"), ("episode_index", "int64"),
                          ("index", "int64"), ("task_index", "int64"))}}}
    (root / "meta").mkdir(parents=True)
    (root / "meta" / "info.json").write_text(json.dumps(info))
    state = pa.array(q.reshape(-1, dof).astype(np.float32).tolist(), type=pa.list_(pa.float32(), dof))
    table = pa.table({key: state, "action": state, "timestamp": pa.array(t.reshape(-1), pa.float32()),
                      "frame_index": np.tile(np.arange(k), n), "episode_index": np.repeat(np.arange(n), k),
                      "index": np.arange(n * k), "task_index": np.zeros(n * k, dtype=np.int64)})
    (root / "data" / "chunk-000").mkdir(parents=True)
    pq.write_table(table.take(np.random.default_rng(0).permutation(n * k)), root / "data/chunk-000/file-000.parquet")
    return root


def test_our_lerobot_export_imports_back_within_float32(tmp_path, capsys):
    ts = generate_demonstrations("reach+x|reach-z", 4, seed=0, horizon=10, progress=False)
    save_trajectories(tmp_path / "ds", ts)
    assert run_cli(["export", str(tmp_path / "ds"), "--out", str(tmp_path / "lr")], capsys)[0] == 0
    code, cap = run_cli(["import", str(tmp_path / "lr"), "--out", str(tmp_path / "back")], capsys)
    assert code == 0, cap.err
    back = load_trajectories(tmp_path / "back")
    assert back.q.shape == ts.q.shape
    assert np.abs(back.q - ts.q).max() <= 4e-7  # float32 storage: half an ulp at |q| < 4 is 2.4e-7, plus interpolation
    assert back.meta["import"]["format"] == "lerobot" and back.meta["import"]["rejected_outside_joint_limits"] == 0
    assert back.meta["dt"] == pytest.approx(ts.meta["dt"], rel=1e-6)


def test_csv_irregular_timestamps_resample_exactly(tmp_path, capsys):
    rng = np.random.default_rng(1)
    episodes = []
    for _ in range(2):
        t = np.sort(np.concatenate([[0.0, 2.0], rng.uniform(0, 2, 25)]))  # irregular, 27 frames
        episodes.append((t + 0.5, A + np.outer(t, B)))  # linear in time: linear interpolation is exact
    src = write_csv(tmp_path / "demos.csv", episodes)
    code, cap = run_cli(["import", str(src), "--out", str(tmp_path / "lin"), "--horizon", "8"], capsys)
    assert code == 0, cap.err
    q = load_trajectories(tmp_path / "lin").q
    expected = A + np.outer(np.linspace(0, 2, 9), B)
    assert q.shape == (2, 9, 7) and np.abs(q - expected).max() < 1e-12
    # by arc length: a straight joint-space line run at rising speed (q = A + B t^2) gives evenly spaced states
    t = np.sort(rng.uniform(0, 1.2, 30))
    t[0], t[-1] = 0.0, 1.2
    src = write_csv(tmp_path / "arc.csv", [(t, A + np.outer(t**2, B))])
    assert run_cli(["import", str(src), "--out", str(tmp_path / "arc"), "--horizon", "6", "--resample", "arc"],
                   capsys)[0] == 0
    q = load_trajectories(tmp_path / "arc").q[0]
    assert np.abs(q - (A + np.outer(np.linspace(0, 1.44, 7), B))).max() < 1e-12


def test_lerobot_layout_written_with_pyarrow_reads_correctly(tmp_path, capsys):
    q = A + np.outer(np.linspace(0, 1, 13), B)[None] * np.array([1.0, -1.0, 0.5])[:, None, None]
    t = np.tile(np.arange(13) / 30, (3, 1))
    root = lerobot_by_pyarrow(tmp_path / "lr", q, t, key="observation.joints")
    code, cap = run_cli(["import", str(root), "--out", str(tmp_path / "out"), "--state-key", "observation.joints"],
                        capsys)
    assert code == 0, cap.err
    ts = load_trajectories(tmp_path / "out")
    assert np.abs(ts.q - q.astype(np.float32)).max() < 1e-12  # frames put back in order, values as stored
    assert ts.meta["dt"] == pytest.approx(1 / 30, rel=1e-6) and ts.horizon == 12
    train_policy(tmp_path / "out", tmp_path / "run", TrainConfig(preset="tiny", steps=2, batch_size=2, threads=1,
                                                                  device="cpu"), progress=False)
    assert (tmp_path / "run" / "model.safetensors").is_file()


def test_out_of_limit_episodes_are_rejected_and_counted(tmp_path, capsys):
    lim = fr3_limits()
    t = np.linspace(0, 1, 11)
    inside = A + np.outer(t, B)
    outside = inside.copy()
    outside[:, 0] = np.linspace(lim.upper[0] - 0.1, lim.upper[0] + 0.1, 11)
    np.savez(tmp_path / "d.npz", q=np.stack([inside, outside, inside]), t=t)
    code, cap = run_cli(["import", str(tmp_path / "d.npz"), "--out", str(tmp_path / "ok")], capsys)
    assert code == 0 and "wrote 2 of 3 episodes" in cap.out and "1 rejected" in cap.out
    meta = load_trajectories(tmp_path / "ok").meta["import"]
    assert meta["rejected"] == ["episode 1"] and meta["kept"] == ["episode 0", "episode 2"]
    assert "rejected episode 1: joint 1 = 2.7437 rad at t = 0.500 s is above" not in cap.out  # the first frame outside
    assert "rejected episode 1: joint 1 = 2.7637 rad at t = 0.600 s is above the FR3's 2.7437; 5 of 11" in cap.out


def test_bad_input_one_line_errors_nothing_written(tmp_path, capsys):
    t = np.linspace(0, 1, 5)
    q = A + np.outer(t, B)
    nan_t, back_t = t.copy(), t.copy()
    nan_t[2], back_t[3] = np.nan, 0.1
    cases = {
        "six": (lerobot_by_pyarrow(tmp_path / "six", q[None, :, :6], t[None], dof=6), "has 6 values per frame"),
        "nan": (write_csv(tmp_path / "nan.csv", [(nan_t, q)]), "timestamp 2 is NaN"),
        "back": (write_csv(tmp_path / "back.csv", [(back_t, q)]), "not strictly increasing"),
        "key": (lerobot_by_pyarrow(tmp_path / "key", q[None], t[None]), "no state key 'joints' (it has: action, "),
    }
    for name, (src, message) in cases.items():
        extra = ["--state-key", "joints"] if name == "key" else []
        out = tmp_path / f"out_{name}"
        code, cap = run_cli(["import", str(src), "--out", str(out), *extra], capsys)
        assert code == 2 and message in cap.err and len(cap.err.strip().splitlines()) == 1, (name, cap.err)
        assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporaries left
