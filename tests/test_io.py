"""Trajectory-set files: round trips through both layouts, and one-line errors for bad files."""

import numpy as np
import pytest

from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet, load_trajectories, save_trajectories


def _set(n=4, T=5):
    rng = np.random.default_rng(0)
    return TrajectorySet(q=rng.standard_normal((n, T, 7)), ee=rng.standard_normal((n, T, 3)),
                         label=np.arange(n) % 2, meta={"spec": "reach+x", "seed": 3})


@pytest.mark.parametrize("name", ["set.npz", "dataset_dir"])
def test_round_trip(tmp_path, name):
    ts = _set()
    save_trajectories(tmp_path / name, ts)
    back = load_trajectories(tmp_path / name)
    np.testing.assert_array_equal(back.q, ts.q)
    np.testing.assert_array_equal(back.ee, ts.ee)
    np.testing.assert_array_equal(back.label, ts.label)
    assert back.meta == ts.meta and back.horizon == 4 and len(back) == 4
    assert not list(tmp_path.rglob(".*.tmp"))  # atomic writes leave no temp files


def test_corrupt_and_missing_files_give_one_line_errors(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_text("not an archive")
    with pytest.raises(MotioncompError, match="corrupt trajectory file .*not a valid .npz") as e:
        load_trajectories(bad)
    assert "\n" not in str(e.value) and "pickle" not in str(e.value)
    with pytest.raises(MotioncompError, match="no trajectory set"):
        load_trajectories(tmp_path / "missing")


def test_rejects_wrong_shapes_and_nan(tmp_path):
    np.savez(tmp_path / "flat.npz", q=np.zeros((4, 7)))
    with pytest.raises(MotioncompError, match=r"shape \(N, L\+1, dof\)"):
        load_trajectories(tmp_path / "flat.npz")
    q = np.zeros((2, 3, 7))
    q[1, 2, 3] = np.nan
    np.savez(tmp_path / "nan.npz", q=q)
    with pytest.raises(MotioncompError, match="NaN"):
        load_trajectories(tmp_path / "nan.npz")
