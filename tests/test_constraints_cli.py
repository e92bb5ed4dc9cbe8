"""``sample`` and ``compose`` with a scene and a goal: the output records the scene, clearances and collisions;
bad constraint input fails in one line and writes nothing."""

import json

import numpy as np
import pytest
from cli_helpers import run_cli
from explore_runs import tiny_runs  # noqa: F401  (module fixture)

from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.kinematics import default_fk
from motioncomp.scene import Scene, Sphere, save_scene
from motioncomp.trajectories import load_trajectories


def test_sample_with_obstacles_records_clearance_and_collisions(tiny_runs, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "s.npz"
    code, cap = run_cli(["sample", str(tiny_runs[0]), "--out", str(out), "--n", "3", "--no-progress",
                         "--obstacle", "sphere:0.3,0.4,0.5,0.05", "--obstacle", "box:-0.3,0.3,0.4,0.05,0.05,0.05",
                         "--table", "0.0", "--constraint-weight", "1.5"], capsys)
    assert code == 0, cap.err
    c = load_trajectories(out).meta["constraints"]
    assert len(c["scene"]["obstacles"]) == 2 and c["scene"]["table"] == {"height": 0.0}
    assert c["constraint_weight"] == 1.5 and len(c["min_clearance"]) == 3 and len(c["collides"]) == 3
    assert all(isinstance(v, bool) for v in c["collides"]) and 0.0 <= c["collision_rate"] <= 1.0


def test_compose_with_a_scene_file_and_a_goal(tiny_runs, tmp_path, capsys):  # noqa: F811
    scene = tmp_path / "scene.json"
    save_scene(scene, Scene((Sphere((0.3, -0.4, 0.5), 0.05),)))
    goal = default_fk().ee(home_qpos()) + np.array([0.0, 0.0, -0.05])
    out = tmp_path / "c.npz"
    code, cap = run_cli(["compose", *map(str, tiny_runs), "--out", str(out), "--n", "2", "--no-progress",
                         "--scene", str(scene), "--goal", ",".join(f"{v:.4f}" for v in goal)], capsys)
    assert code == 0, cap.err
    c = load_trajectories(out).meta["constraints"]
    assert c["goal"] == pytest.approx(list(goal), abs=1e-4) and len(c["goal_error"]) == 2
    assert c["scene"]["obstacles"][0]["radius"] == 0.05


@pytest.mark.parametrize("args,match", [
    (["--obstacle", "sphere:0.3,0.4,0.5,0.05", "--constraint-weight", "-1"], "a negated constraint is an attractor"),
    (["--goal", "1.3,0,0.4"], "m from the shoulder, the FR3 reaches about 0.8"),
    (["--obstacle", "sphere:0.3,0.4,nan,0.05"], "finite"),
    (["--obstacle", "cone:0,0,0,1"], "expected sphere"),
    (["--obstacle", "sphere:0.55,0.0,0.62,0.05"], "already intersects the arm at the start state"),
])
def test_bad_constraints_fail_in_one_line_and_write_nothing(tiny_runs, tmp_path, capsys, args, match):  # noqa: F811
    out = tmp_path / "bad.npz"
    code, cap = run_cli(["sample", str(tiny_runs[0]), "--out", str(out), "--n", "2", "--no-progress", *args], capsys)
    assert code != 0 and match in cap.err and len(cap.err.strip().splitlines()) == 1, cap.err
    assert not out.exists()


def test_execute_with_a_scene_file(tiny_runs, tmp_path, capsys):  # noqa: F811
    sampled = tmp_path / "s.npz"
    assert run_cli(["sample", str(tiny_runs[0]), "--out", str(sampled), "--n", "1", "--no-progress"], capsys)[0] == 0
    scene = tmp_path / "scene.json"
    save_scene(scene, Scene((Sphere((0.0, 0.6, 0.3), 0.05),)))
    code, cap = run_cli(["execute", str(sampled), "--out", str(tmp_path / "e.npz"), "--json", str(tmp_path / "e.json"),
                         "--scene", str(scene), "--no-progress"], capsys)
    assert code == 0, cap.err
    summary = json.loads((tmp_path / "e.json").read_text())
    assert summary["scene"]["obstacles"][0]["type"] == "sphere" and "fraction_obstacle_collision" in summary


def test_evaluate_reports_the_scene_of_an_input(tiny_runs, tmp_path, capsys):  # noqa: F811
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    common = ["--n", "4", "--no-progress"]
    assert run_cli(["sample", str(tiny_runs[0]), "--out", str(a), *common, "--obstacle", "sphere:0.3,0.4,0.5,0.05"],
                   capsys)[0] == 0
    assert run_cli(["sample", str(tiny_runs[1]), "--out", str(b), *common], capsys)[0] == 0
    code, cap = run_cli(["evaluate", str(a), str(b), "--json", str(tmp_path / "ev.json")], capsys)
    assert code == 0, cap.err
    ev = json.loads((tmp_path / "ev.json").read_text())
    assert set(ev["scene"]) == {"a"} and 0.0 <= ev["scene"]["a"]["collision_rate"] <= 1.0
    # the 1 kHz referee sees every state the sample's own states do, and more
    assert ev["scene"]["a"]["referee_collision_free"] <= 1.0 - ev["scene"]["a"]["collision_rate"]
    recorded = load_trajectories(a).meta["constraints"]
    assert ev["scene"]["a"]["min_clearance_m"] == pytest.approx(min(recorded["min_clearance"]), abs=1e-6)
    assert "a: in a scene of 1 obstacle(s), collision rate" in cap.out
