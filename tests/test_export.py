"""LeRobot export: every column, dtype and count read back with pyarrow, stats against numpy, the
round trip, refusals over existing directories, nothing partial on failure, and LeRobot's own loader."""

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from motioncomp.cli.main import main
from motioncomp.data.generate import generate_demonstrations
from motioncomp.export.atomic_dir import write_dir_atomically
from motioncomp.export.lerobot_read import read_lerobot
from motioncomp.export.stats import QUANTILES
from motioncomp.robot.fr3 import joint_limits, load_fr3
from motioncomp.robot.kinematics import default_fk
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet, load_trajectories, save_trajectories

N, L = 4, 10
DATA = "data/chunk-000/file-000.parquet"
EPISODES = "meta/episodes/chunk-000/file-000.parquet"


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    """A tiny generated dataset of a two-part mixture (labels [1, 1, 1, 0] for this seed)."""
    ts = generate_demonstrations("reach+x|reach-z", N, seed=0, horizon=L, progress=False)
    assert sorted(set(ts.label.tolist())) == [0, 1]
    path = tmp_path_factory.mktemp("demos") / "ds"
    save_trajectories(path, ts)
    return path, ts


@pytest.fixture(scope="module")
def samples(tmp_path_factory):
    """A sample-like .npz set: no labels or params, dt 0.1 s, a composed spec."""
    lo, hi = joint_limits()
    q = np.random.default_rng(0).uniform(lo, hi, size=(3, 6, 7))
    ts = TrajectorySet(q=q, ee=default_fk().ee(q), meta={"kind": "samples", "dt": 0.1, "spec": "blend(a, b)"})
    path = tmp_path_factory.mktemp("samples") / "s.npz"
    save_trajectories(path, ts)
    return path, ts


def export(src, out, *args):
    main(["export", str(src), "--out", str(out), *args])
    return out


def test_data_columns_dtypes_and_counts(demos, tmp_path):
    src, ts = demos
    out = export(src, tmp_path / "lr")
    t = L + 1
    table = pq.read_table(out / DATA)
    vec = pa.list_(pa.float32(), 7)
    assert table.schema == pa.schema([("observation.state", vec), ("action", vec), ("timestamp", pa.float32()),
                                      ("frame_index", pa.int64()), ("episode_index", pa.int64()),
                                      ("index", pa.int64()), ("task_index", pa.int64())])
    assert table.num_rows == N * t and pq.ParquetFile(out / DATA).num_row_groups == N
    state = np.array(table["observation.state"].to_pylist(), dtype=np.float32).reshape(N, t, 7)
    action = np.array(table["action"].to_pylist(), dtype=np.float32).reshape(N, t, 7)
    np.testing.assert_array_equal(state, ts.q.astype(np.float32))
    np.testing.assert_array_equal(action[:, :-1], state[:, 1:])  # the next joint position
    np.testing.assert_array_equal(action[:, -1], state[:, -1])  # the last frame repeats its state
    frame = np.tile(np.arange(t), N)
    np.testing.assert_array_equal(table["frame_index"].to_numpy(), frame)
    np.testing.assert_array_equal(table["timestamp"].to_numpy(), (frame / 20).astype(np.float32))
    np.testing.assert_array_equal(table["episode_index"].to_numpy(), np.repeat(np.arange(N), t))
    np.testing.assert_array_equal(table["index"].to_numpy(), np.arange(N * t))
    # tasks in order of first appearance: label 1 (reach-z) is task 0, label 0 (reach+x) task 1
    np.testing.assert_array_equal(table["task_index"].to_numpy(), np.repeat(1 - ts.label, t))


def test_metadata_files(demos, tmp_path):
    src, ts = demos
    out = export(src, tmp_path / "lr")
    t = L + 1
    info = json.loads((out / "meta/info.json").read_text())
    names = [load_fr3().joint(j).name for j in range(7)]
    assert (info["codebase_version"], info["robot_type"], info["fps"]) == ("v3.0", "franka_fr3", 20)
    assert (info["total_episodes"], info["total_frames"], info["total_tasks"]) == (N, N * t, 2)
    assert info["splits"] == {"train": f"0:{N}"} and info["video_path"] is None
    assert info["data_path"].format(chunk_index=0, file_index=0) == DATA
    assert info["features"]["observation.state"] == {"dtype": "float32", "shape": [7], "names": names}
    assert info["features"]["action"] == info["features"]["observation.state"]
    assert info["features"]["index"] == {"dtype": "int64", "shape": [1], "names": None}
    tasks = pq.read_table(out / "meta/tasks.parquet").to_pydict()
    assert tasks == {"task_index": [0, 1], "task": ["reach-z", "reach+x"]}
    assert json.loads(pq.read_schema(out / "meta/tasks.parquet").metadata[b"pandas"])["index_columns"] == ["task"]
    ep = pq.read_table(out / EPISODES).to_pydict()
    assert ep["episode_index"] == list(range(N)) and ep["length"] == [t] * N
    assert ep["tasks"] == [[ts.meta["label_names"][i]] for i in ts.label]
    assert ep["dataset_from_index"] == [i * t for i in range(N)]
    assert ep["dataset_to_index"] == [(i + 1) * t for i in range(N)]
    assert ep["data/chunk_index"] == ep["data/file_index"] == [0] * N
    q1 = ts.q[1].astype(np.float32).astype(np.float64)
    np.testing.assert_allclose(ep["stats/observation.state/mean"][1], q1.mean(axis=0), rtol=1e-12)
    assert ep["stats/observation.state/count"][1] == [t] and ep["stats/frame_index/max"][1] == [L]


def test_stats_against_numpy(demos, tmp_path):
    src, ts = demos
    out = export(src, tmp_path / "lr")
    stats = json.loads((out / "meta/stats.json").read_text())
    table = pq.read_table(out / DATA)
    assert set(stats) == set(table.column_names)
    for name in table.column_names:
        x = np.array(table[name].to_pylist(), dtype=np.float64).reshape(table.num_rows, -1)
        s = stats[name]
        assert s["count"] == [N * (L + 1)]
        for key, ref in [("min", x.min(0)), ("max", x.max(0)), ("mean", x.mean(0)), ("std", x.std(0))]:
            np.testing.assert_allclose(s[key], ref, rtol=1e-12, atol=1e-15, err_msg=f"{name} {key}")
        for q in QUANTILES:
            np.testing.assert_allclose(s[f"q{round(q * 100):02d}"], np.quantile(x, q, axis=0), rtol=1e-12)
    assert stats["index"]["max"] == [N * (L + 1) - 1] and len(stats["action"]["std"]) == 7


def test_round_trip(demos, tmp_path):
    """q is stored as float32, so the round trip gives the float32-cast original exactly."""
    src, ts = demos
    back = read_lerobot(export(src, tmp_path / "lr"))
    np.testing.assert_array_equal(back.q, ts.q.astype(np.float32).astype(np.float64))
    assert np.abs(back.q - ts.q).max() < 1e-6
    np.testing.assert_array_equal(back.ee, default_fk().ee(back.q))
    np.testing.assert_allclose(back.ee, ts.ee, atol=5e-3)  # FK of the tracked q vs the recorded ee path
    np.testing.assert_array_equal(back.label, ts.label)
    np.testing.assert_array_equal(back.params, ts.params)  # NaN where unused, in the same places
    assert back.meta == ts.meta


def test_samples_npz_fps_and_a_foreign_dataset(samples, tmp_path):
    src, ts = samples
    out = export(src, tmp_path / "lr")
    info = json.loads((out / "meta/info.json").read_text())
    assert info["fps"] == 10 and info["total_tasks"] == 1
    assert pq.read_table(out / "meta/tasks.parquet")["task"].to_pylist() == ["blend(a, b)"]
    assert "motioncomp/label" not in pq.read_schema(out / EPISODES).names
    back = read_lerobot(out)
    np.testing.assert_array_equal(back.q, ts.q.astype(np.float32).astype(np.float64))
    assert back.label is None and back.params is None and back.meta == ts.meta
    fast = export(src, tmp_path / "fast", "--fps", "25")
    assert json.loads((fast / "meta/info.json").read_text())["fps"] == 25
    np.testing.assert_allclose(pq.read_table(fast / DATA)["timestamp"].to_numpy()[:6], np.arange(6) / 25, rtol=1e-7)
    (fast / "meta/motioncomp.json").unlink()  # as a dataset from elsewhere: meta from info.json and tasks
    other = read_lerobot(fast)
    assert other.meta["dt"] == pytest.approx(0.04) and other.meta["label_names"] == ["blend(a, b)"]
    np.testing.assert_array_equal(other.label, np.zeros(3, dtype=np.int64))


def test_refuses_existing_outputs_and_never_replaces_other_data(demos, samples, tmp_path, capsys):
    src, _ = demos
    out = export(src, tmp_path / "lr")
    with pytest.raises(SystemExit) as e:
        export(samples[0], out)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "already exists" in err and "--overwrite" in err and "\n" not in err
    export(samples[0], out, "--overwrite")  # an earlier export is replaced
    assert json.loads((out / "meta/info.json").read_text())["total_episodes"] == 3
    before = sorted(p.name for p in src.iterdir())
    for source, target in ((samples[0], src), (src, samples[0])):  # a motioncomp dataset dir, a file
        with pytest.raises(SystemExit):
            export(source, target, "--overwrite")
        assert "not replacing it" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        export(src, src, "--overwrite")
    assert "is the input INPUT" in capsys.readouterr().err
    assert sorted(p.name for p in src.iterdir()) == before and load_trajectories(src).q.shape == (N, L + 1, 7)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_failure_leaves_nothing_partial(tmp_path):
    def broken(root):
        (root / "meta").mkdir()
        (root / "meta/info.json").write_text('{"codebase_version": "v3.0", "features": {}}')
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_dir_atomically(tmp_path / "new", broken)
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "old/meta").mkdir(parents=True)
    (tmp_path / "old/meta/info.json").write_text('{"codebase_version": "v3.0", "features": {"x": {}}}')
    with pytest.raises(RuntimeError):
        write_dir_atomically(tmp_path / "old", broken, overwrite=True, replaceable=lambda p: True)
    assert [p.name for p in tmp_path.iterdir()] == ["old"] and '"x"' in (tmp_path / "old/meta/info.json").read_text()


def test_bad_input_gives_one_line_errors(samples, tmp_path, capsys):
    src, ts = samples
    with pytest.raises(SystemExit) as e:
        export(src, tmp_path / "x", "--format", "csv")
    assert e.value.code == 2 and not (tmp_path / "x").exists()
    capsys.readouterr()
    save_trajectories(tmp_path / "nodt.npz", TrajectorySet(q=ts.q, meta={}))
    for path, message in [(tmp_path / "missing.npz", "no trajectory set"), (tmp_path / "nodt.npz", "pass --fps")]:
        with pytest.raises(SystemExit) as e:
            export(path, tmp_path / "y")
        err = capsys.readouterr().err.strip()
        assert e.value.code == 2 and message in err and "\n" not in err
    assert not (tmp_path / "y").exists()
    with pytest.raises(MotioncompError, match="not a LeRobot dataset"):
        read_lerobot(tmp_path)


def test_load_trajectories_reads_an_export(demos, tmp_path):
    src, ts = demos
    back = load_trajectories(export(src, tmp_path / "lr"))
    np.testing.assert_array_equal(back.q, ts.q.astype(np.float32).astype(np.float64))


def test_lerobot_dataset_loads_the_export(demos, tmp_path):
    lerobot_dataset = pytest.importorskip("lerobot.datasets.lerobot_dataset",
                                          reason="the lerobot package is not installed (optional; not a dependency)")
    src, ts = demos
    ds = lerobot_dataset.LeRobotDataset(repo_id="local/x", root=export(src, tmp_path / "lr"))
    assert (len(ds), ds.num_episodes, ds.fps) == (N * (L + 1), N, 20)
    item = ds[L + 2]  # episode 1, frame 1
    np.testing.assert_array_equal(item["observation.state"].numpy(), ts.q[1, 1].astype(np.float32))
    np.testing.assert_array_equal(item["action"].numpy(), ts.q[1, 2].astype(np.float32))
    assert item["task"] == ts.meta["label_names"][ts.label[1]] and int(item["frame_index"]) == 1
