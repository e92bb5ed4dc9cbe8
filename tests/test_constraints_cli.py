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


SAMPLER_FLAGS = {"ddpm": [], "ddim": [], "ula": ["--ula.mcmc-steps", "1"], "uhmc": ["--uhmc.mcmc-steps", "1"],
                 "smc": ["--smc.particles", "2", "--smc.mcmc-steps", "1"]}


@pytest.mark.parametrize("sampler", list(SAMPLER_FLAGS))
def test_compose_with_a_scene_file_and_a_goal(tiny_runs, tmp_path, capsys, sampler):  # noqa: F811
    scene = tmp_path / "scene.json"
    save_scene(scene, Scene((Sphere((0.3, -0.4, 0.5), 0.05),)))
    goal = default_fk().ee(home_qpos()) + np.array([0.0, 0.0, -0.05])
    out = tmp_path / "c.npz"
    code, cap = run_cli(["compose", *map(str, tiny_runs), "--out", str(out), "--n", "2", "--no-progress",
                         "--scene", str(scene), "--goal", ",".join(f"{v:.4f}" for v in goal),
                         "--sampler", sampler, *SAMPLER_FLAGS[sampler]], capsys)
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


@pytest.mark.parametrize("command", ["sample", "execute"])
def test_no_output_may_overwrite_the_scene_file(tiny_runs, tmp_path, capsys, command):  # noqa: F811
    scene = tmp_path / "cell" / "scene.json"
    scene.parent.mkdir()
    save_scene(scene, Scene((Sphere((0.0, 0.6, 0.3), 0.05),)))
    before = scene.read_bytes()
    if command == "sample":  # an output directory that holds the scene file
        args = ["sample", str(tiny_runs[0]), "--out", str(scene.parent), "--n", "1", "--overwrite"]
        match = f"--out {scene.parent} contains the input --scene {scene}"
    else:  # the scene file itself as the summary's path
        trajs = tmp_path / "s.npz"
        assert run_cli(["sample", str(tiny_runs[0]), "--out", str(trajs), "--n", "1", "--no-progress"], capsys)[0] == 0
        args = ["execute", str(trajs), "--out", str(tmp_path / "e.npz"), "--json", str(scene), "--overwrite"]
        match = f"--json {scene} is the input --scene {scene}"
    code, cap = run_cli([*args, "--scene", str(scene), "--no-progress"], capsys)
    assert code != 0 and match in cap.err and len(cap.err.strip().splitlines()) == 1, cap.err
    assert scene.read_bytes() == before and not (tmp_path / "e.npz").exists()


def test_sample_with_self_collision_records_it(tiny_runs, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "s.npz"
    code, cap = run_cli(["sample", str(tiny_runs[0]), "--out", str(out), "--n", "2", "--no-progress",
                         "--self-collision"], capsys)
    assert code == 0, cap.err
    c = load_trajectories(out).meta["constraints"]
    assert c["self_collision"] is True and c["scene"]["obstacles"] == []


@pytest.mark.slow
@pytest.mark.parametrize("sampler", ["mala", "hmc"])
def test_metropolis_samplers_sample_an_energy_policy_with_a_scene_and_a_goal(tmp_path_factory, capsys, sampler):
    from explore_runs import HORIZON
    from motioncomp.diffusion.train import TrainConfig, train_policy
    from motioncomp.trajectories import TrajectorySet, save_trajectories

    root = tmp_path_factory.getbasetemp() / "energy_run"
    if not (root / "run").exists():  # one tiny energy-parameterised run for both samplers
        s = np.linspace(0.0, 1.0, HORIZON + 1)[None, :, None]
        q = home_qpos()[None, None] + 0.3 * s * np.array([1.0, 0.5, 0.0, 0.5, 0.0, 0.3, 0.0]) + np.zeros((8, 1, 1))
        save_trajectories(root / "data", TrajectorySet(q=q, meta={"robot": "fr3", "spec": "sweep", "dt": 0.05}))
        cfg = TrainConfig(preset="tiny", steps=4, batch_size=4, seed=0, device="cpu", parameterisation="energy",
                          warmup=1, log_every=2, val_every=4, save_every=4)
        train_policy(root / "data", root / "run", cfg, progress=False)
    goal = default_fk().ee(home_qpos()) + np.array([0.0, 0.0, -0.03])
    out = tmp_path_factory.mktemp(sampler) / "s.npz"
    code, cap = run_cli(["sample", str(root / "run"), "--out", str(out), "--n", "2", "--no-progress",
                         "--sampler", sampler, "--steps", "10", f"--{sampler}.mcmc-steps", "1",
                         "--obstacle", "sphere:0.3,0.4,0.5,0.05", "--goal", ",".join(f"{v:.4f}" for v in goal)], capsys)
    assert code == 0, cap.err
    c = load_trajectories(out).meta["constraints"]
    assert len(c["min_clearance"]) == 2 and len(c["goal_error"]) == 2
    assert load_trajectories(out).meta["sampler_stats"]["acceptance"] is not None
