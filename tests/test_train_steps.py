"""The training-steps measurement: a policy retrained with its own steps is itself again; other steps are scored."""

import math

import numpy as np

from motioncomp.study.layout import Q0_FILE, Q0_KEY
from motioncomp.study.skills import train_many
from motioncomp.study.train_steps import bench_train_steps, markdown


def test_retraining_with_the_runs_own_steps_reproduces_its_scores_and_other_steps_are_scored(tmp_path):
    from motioncomp.robot.workspace import random_initial_states

    root = tmp_path / "run"
    train_many(["reach+x"], root, preset="smoke", device="cpu", progress=False, log=lambda s: None)  # 30 steps
    (root / Q0_KEY).mkdir(parents=True)
    np.save(root / Q0_KEY / Q0_FILE, random_initial_states(12, np.random.default_rng(0)))
    result = bench_train_steps(root, [30, 10], tmp_path / "new", specs=("reach+x",), preset="smoke", levels=5,
                               n_boot=20, log=lambda s: None)
    same, fewer = result["rows"]
    assert (same["steps"], fewer["steps"]) == (30, 10) and set(result["wall_s"]) == {30, 10}
    for g in ("g1", "g100"):
        assert same[g]["new"] == same[g]["old"]["value"] and same[g]["inside"]  # the same weights, the same samples
        assert same[g]["between"] < 0  # paired MMD of a set with itself: the unbiased estimate's diagonal is dropped
        assert math.isfinite(fewer[g]["new"]) and isinstance(fewer[g]["inside"], bool)
    assert same["val_new"] == same["val_old"] and fewer["val_new"] != fewer["val_old"]
    table = markdown(result)
    assert table.count("| reach+x |") == 2 and "K=30:" in table and "K=10:" in table
