"""The explorer with a scene: obstacles as gizmos whose release resamples with the constraints, sizes, Save scene,
the sampler menu, and the saved samples' command with the scene file."""

import shlex
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from explore_runs import run_printed_command, tiny_runs  # noqa: F401 (fixture)
from motioncomp.cli.main import main
from motioncomp.commands.scenes import ConstraintRequest
from motioncomp.explore.engine import Engine, Request, clearance_of
from motioncomp.explore.obstacles import moved, pose_of, resized, size_of
from motioncomp.explore.screenshot import free_port
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene import Box, Capsule, Scene, Sphere, load_scene
from motioncomp.trajectories import load_trajectories

FAR = (0.2, -0.5, 0.25)  # out of the tiny policies' way
WEIGHTS = (1.0, 0.0)  # the first tiny policy alone moves the hand about 4.5 cm; the blend hardly moves


def in_the_way(engine: Engine) -> tuple[float, float, float]:
    """A point 11 cm from the hand's start along its mean motion: a 2 cm ball there clears the arm at the start
    by about 1.5 cm, and every unconstrained sample of the first policy runs into it."""
    ee = engine.compose(Request(weights=WEIGHTS, n=8)).composed.ee
    d = ee[:, -1].mean(0) - ee[:, 0].mean(0)
    return tuple(float(v) for v in ee[:, 0].mean(0) + 0.11 * d / np.linalg.norm(d))


def test_gizmo_poses_round_trip_and_sizes_scale():
    shapes = [Sphere((0.3, 0.1, 0.4), 0.05), Box((0.4, 0.0, 0.3), (0.05, 0.02, 0.01), (0.9, 0.1, 0.3, 0.2)),
              Capsule((0.3, -0.2, 0.2), (0.5, -0.1, 0.4), 0.03)]
    for o in shapes:
        back = moved(o, *pose_of(o))
        for a, b in zip(np.concatenate([np.ravel(v) for v in vars(o).values() if not isinstance(v, str)]),
                        np.concatenate([np.ravel(v) for v in vars(back).values() if not isinstance(v, str)])):
            assert a == pytest.approx(b, abs=1e-9)
        assert size_of(resized(o, 0.08)) == pytest.approx(0.08)
    cap = moved(shapes[2], (0.0, 0.0, 0.5), (1.0, 0.0, 0.0, 0.0))  # translated and turned upright; length 0.3 m
    np.testing.assert_allclose(cap.start, (0, 0, 0.35), atol=1e-12)
    np.testing.assert_allclose(cap.end, (0, 0, 0.65), atol=1e-12)
    assert resized(shapes[1], 0.1).half_extents == pytest.approx((0.1, 0.04, 0.02))


@pytest.fixture(scope="module")
def engine(tiny_runs):  # noqa: F811
    return Engine(tiny_runs)


@pytest.mark.slow  # 8.6 s on the loaded 2-core box (a server, three compositions)
def test_dropping_an_obstacle_into_the_paths_resamples_around_it(engine, tiny_runs, tmp_path):  # noqa: F811
    from motioncomp.explore.server import start_explorer

    target = in_the_way(engine)
    constraints = ConstraintRequest(Scene((Sphere(FAR, 0.02),)), None, 1.0)
    server, app = start_explorer(tiny_runs, port=free_port(), weights=WEIGHTS, save_dir=tmp_path,
                                 constraints=constraints)
    try:
        assert app.sampler._impl.props.options == engine.samplers == ("ddpm", "ddim", "ula", "uhmc", "smc")
        view = app.scene_view
        view.controls[0].position = target  # where a drag takes the gizmo; its events, as viser passes them:
        view.on_gizmo(0, SimpleNamespace(phase="update"))  # while dragging: nothing is resampled
        assert app.worker.wait_idle(120) and app.result.request.constraints.scene.obstacles[0].center == FAR
        view.on_gizmo(0, SimpleNamespace(phase="end"))  # the release: resample with the obstacle there
        assert app.worker.wait_idle(120)
        req = app.result.request
        assert req.constraints.scene.obstacles[0].center == pytest.approx(target)
        free = engine.compose(replace(req, constraints=None)).composed.q
        assert (clearance_of(req.constraints, free) < 0).all()  # without the constraint every sample hits it
        assert (app.result.clearance > 0).all(), app.result.clearance  # with it, none does
        assert f"clear of the obstacles: {req.n}/{req.n}" in app.status.content
        view.sizes[0].value = 0.03  # the size number resizes and resamples
        assert app.worker.wait_idle(120)
        assert app.result.request.constraints.scene.obstacles[0].radius == pytest.approx(0.03)
        app.scene_out.value = "cell.json"
        assert app.save_scene() == (tmp_path / "cell.json").resolve()
        assert load_scene(tmp_path / "cell.json") == app.scene_view.scene()
        assert app.save_scene() is None and "exists" in app.command.content  # not over it unasked
        app.scene_out.value = "../out.json"
        assert app.save_scene() is None and "leaves the save directory" in app.command.content
    finally:
        app.close()
        server.stop()


def test_saved_samples_and_their_command_carry_the_scene(engine, tmp_path, capsys):
    scene = Scene((Sphere(in_the_way(engine), 0.02),))
    req = Request(weights=WEIGHTS, n=3, seed=1, constraints=ConstraintRequest(scene, None, 1.0))
    shown = engine.compose(req)
    cmd = engine.save(req, tmp_path / "saved.npz")
    assert load_scene(tmp_path / "saved_scene.json") == scene
    assert np.array_equal(load_trajectories(tmp_path / "saved.npz").q, shown.composed.q)
    argv = shlex.split(cmd)
    assert argv[argv.index("--scene") + 1] == str(tmp_path / "saved_scene.json")
    again = run_printed_command(argv, tmp_path / "again.npz", capsys)
    assert np.array_equal(again.q, shown.composed.q) and again.meta["constraints"]["min_clearance"]


def test_an_energy_sampler_is_refused_for_eps_policies(engine):
    with pytest.raises(MotioncompError, match="mala needs energy-parameterised policies"):
        engine.compose(Request(weights=WEIGHTS, sampler="mala"))


def test_explore_with_a_bad_scene_is_a_one_line_error(tiny_runs, tmp_path, capsys):  # noqa: F811
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "motioncomp-scene", "version": 1, "obstacles": [{"type": "cone"}]}')
    with pytest.raises(SystemExit) as e:
        main(["explore", *map(str, tiny_runs), "--scene", str(bad), "--port", str(free_port())])
    err = capsys.readouterr().err
    assert e.value.code != 0 and len(err.strip().splitlines()) == 1 and "cone" in err, err
