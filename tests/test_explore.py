"""The explorer without a browser: latest-only worker, engine, save/command round trip, app, scene, CLI errors."""

import shlex
import socket
import threading
from pathlib import Path

import mujoco
import numpy as np
import pytest
from explore_runs import tiny_runs  # noqa: F401 (fixture)

from motioncomp.cli.main import main
from motioncomp.commands.workflows import compose_policies
from motioncomp.explore.engine import Engine, Request, Start
from motioncomp.explore.scene import CELL, _geom_color, body_meshes, cluster_vertices, path_segments
from motioncomp.explore.screenshot import free_port
from motioncomp.explore.worker import LatestWorker
from motioncomp.robot.fr3 import home_qpos, load_fr3
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import load_trajectories


def test_worker_computes_only_the_latest_of_requests_that_arrive_while_busy():
    gate, started, results = threading.Event(), threading.Event(), []

    def compute(x):
        started.set()
        gate.wait(5)
        return x * 10

    w = LatestWorker(compute, lambda seq, req, res: results.append((seq, res)))
    w.submit(1)
    assert started.wait(5)
    for x in (2, 3, 4):  # a fast drag: superseded before the worker is free
        w.submit(x)
    gate.set()
    assert w.wait_idle(5)
    assert w.computed == [1, 4] and results == [(1, 10), (4, 40)]
    w.stop()


def test_worker_reports_errors_and_keeps_serving():
    errors, results = [], []

    def compute(x):
        if x < 0:
            raise MotioncompError("negative")
        return x

    w = LatestWorker(compute, lambda s, q, r: results.append(r), lambda s, q, e: errors.append(str(e)))
    w.submit(-1)
    assert w.wait_idle(5)
    w.submit(2)
    assert w.wait_idle(5)
    assert errors == ["negative"] and results == [2]
    w.stop()


@pytest.fixture(scope="module")
def engine(tiny_runs):  # noqa: F811
    return Engine(tiny_runs)


def test_engine_is_deterministic_weights_move_the_paths_and_parents_are_reused(engine):
    a = engine.compose(Request(weights=(1.0, 1.0), n=6, seed=3))
    b = engine.compose(Request(weights=(1.0, 1.0), n=6, seed=3))
    c = engine.compose(Request(weights=(0.2, 1.0), n=6, seed=3))
    assert a.digest == b.digest != c.digest
    assert a.composed.q.shape == (6, 17, 7) and np.allclose(a.composed.q[:, 0], home_qpos())
    assert c.parents is a.parents and len(a.parents) == 2  # only the weights changed: no resampling
    assert a.parents[0].q.shape == (6, 17, 7)
    d = engine.compose(Request(weights=(0.2, 1.0), n=6, seed=4))
    assert d.parents is not a.parents and a.executability["n"] == 6
    x = a.executability
    assert x["inside_limits"] == 6 and x["jerk_ratio"] > 0 and x["duration_s"] > 0 and len(x["parent_durations_s"]) == 2


def test_the_engine_resolves_the_precision_once_and_records_and_prints_it(tiny_runs, monkeypatch):  # noqa: F811
    from motioncomp.runtime import precision as pr

    monkeypatch.setattr(pr, "bf16_slowdown", lambda device: 0.5)  # the benchmark favours bf16 ...
    monkeypatch.setattr(pr, "native_bf16", lambda device: False)  # ... but the CPU has no native bf16
    slow = Engine(tiny_runs)
    monkeypatch.setattr(pr, "native_bf16", lambda device: True)
    fast, req = Engine(tiny_runs), Request(weights=(1.0, 1.0), n=3, seed=0)
    assert (fast.precision, slow.precision) == ("bf16", "fp32")
    bf16, fp32 = fast.compose(req), slow.compose(req)
    assert bf16.composed.meta["precision"] == "bf16" and fp32.composed.meta["precision"] == "fp32"
    assert bf16.digest != fp32.digest and "--precision bf16" in fast.command(req, Path("x.npz"))


def test_a_parent_is_that_policy_composed_alone(engine, tiny_runs):  # noqa: F811
    r = engine.compose(Request(weights=(0.5, 0.5), n=4, seed=1))
    alone = compose_policies([tiny_runs[1]], [1.0], sampler="ddpm", steps=10, n=4, obs="home", seed=1, device="cpu",
                             precision=engine.precision)
    assert np.array_equal(r.parents[1].q, alone.q)


@pytest.mark.parametrize("start,sampler", [(Start("random"), "ddpm"), (Start("joints", joints=tuple(home_qpos() + 0.1)), "ddim"),
                                           (Start("dataset"), "ddpm")])
def test_save_and_the_printed_command_reproduce_the_samples_on_screen(engine, start, sampler, tmp_path, capsys):
    req = Request(weights=(0.7, 0.3), mode="product", sampler=sampler, n=5, seed=2, start=start)
    shown = engine.compose(req)
    cmd = engine.save(req, tmp_path / "saved.npz")
    assert np.array_equal(load_trajectories(tmp_path / "saved.npz").q, shown.composed.q)
    argv = shlex.split(cmd)
    assert argv[:2] == ["motioncomp", "compose"]
    argv[argv.index("--out") + 1] = str(tmp_path / "again.npz")
    try:
        main(argv[1:])
    except SystemExit as e:
        assert e.code in (0, None), capsys.readouterr().err
    assert np.array_equal(load_trajectories(tmp_path / "again.npz").q, shown.composed.q)
    if start.kind == "random":  # n different draws of the start distribution
        assert len(np.unique(shown.composed.q[:, 0], axis=0)) == 5


def test_engine_rejects_bad_input_in_one_line(engine, tmp_path):
    with pytest.raises(MotioncompError, match="no run directory"):
        Engine([tmp_path / "missing"])
    with pytest.raises(MotioncompError, match="positive sum"):
        engine.compose(Request(weights=(1.0, -1.0)))
    with pytest.raises(MotioncompError, match="inside the FR3 limits"):
        engine.compose(Request(weights=(1.0, 1.0), start=Start("joints", joints=(9.0,) * 7)))


def _cli(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    return e.value.code, capsys.readouterr().err


def test_cli_port_in_use_and_bad_policy_are_one_line_errors(tiny_runs, tmp_path, capsys):  # noqa: F811
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        code, err = _cli(["explore", *map(str, tiny_runs), "--port", str(s.getsockname()[1])], capsys)
    assert code == 2 and "in use" in err and err.count("\n") == 1
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "config.json").write_text("{not json")
    code, err = _cli(["explore", str(tmp_path / "bad"), "--port", str(free_port())], capsys)
    assert code == 2 and err.startswith("motioncomp: error:") and err.count("\n") == 1


@pytest.mark.parametrize("args, needle", [
    (["--weights", "0.5"], "1 values for 2 runs"),
    (["--weights", "0.5,3"], "[-1, 2]"),
    (["--weights", "a,b"], "--weights must be numbers"),
    (["--screenshot", "{tmp}/shot.jpg"], "name the file *.png"),
    (["--screenshot", "{tmp}/old.png"], "--overwrite"),
    (["--screenshot", "{tmp}/notes.txt/shot.png"], "is a file"),
])
def test_cli_weights_and_screenshot_bad_input_are_one_line_errors(tiny_runs, tmp_path, capsys, args, needle):  # noqa: F811
    (tmp_path / "old.png").write_bytes(b"an earlier screenshot")
    (tmp_path / "notes.txt").write_text("a file")
    argv = ["explore", *map(str, tiny_runs), "--port", str(free_port()), *(a.format(tmp=tmp_path) for a in args)]
    code, err = _cli(argv, capsys)
    assert code == 2 and needle in err and err.count("\n") == 1, err
    assert (tmp_path / "old.png").read_bytes() == b"an earlier screenshot"


def test_weights_given_at_start_set_the_sliders_and_the_first_composition(tiny_runs):  # noqa: F811
    from motioncomp.explore.server import start_explorer

    server, app = start_explorer(tiny_runs, port=free_port(), weights=(0.25, 1.5))
    try:
        assert [s.value for s in app.weights] == [0.25, 1.5]
        assert app.result.request.weights == (0.25, 1.5)
        assert app.result.digest == app.engine.compose(app.request()).digest
    finally:
        app.close()
        server.stop()


def test_app_redraws_on_a_weight_change_saves_and_plays(tiny_runs, tmp_path):  # noqa: F811
    from motioncomp.explore.server import start_explorer

    server, app = start_explorer(tiny_runs, port=free_port(), out=Path("c.npz"), save_dir=tmp_path)
    try:
        first = app.result.digest
        assert first in app.status.content
        app.weights[0].value = 0.25  # what a slider move does: on_update -> submit
        assert app.worker.wait_idle(60)
        assert app.result.request.weights == (0.25, 1.0) and app.result.digest != first
        assert app.result.digest in app.status.content
        assert app.result.digest == app.engine.compose(app.request()).digest
        cmd = app.save()
        assert cmd in app.command.content and (tmp_path / "c.npz").is_file()
        q = app.result.composed.q[0]
        assert np.allclose(app.frame(0.0), q[0]) and np.allclose(app.frame(app.engine.dt * 16 + 0.01), q[-1])
        assert np.allclose(app.frame(app.engine.dt * 2.5), (q[2] + q[3]) / 2)
    finally:
        app.close()
        server.stop()


def test_meshes_posed_by_their_bodies_match_mujoco_geoms():
    model = load_fr3()
    data = mujoco.MjData(model)
    data.qpos[:7] = home_qpos() + np.linspace(-0.3, 0.3, 7)
    mujoco.mj_kinematics(model, data)
    meshes = body_meshes(model, cell=0.0)  # unclustered: the same vertices in the same order
    visual = [g for g in range(model.ngeom) if model.geom_group[g] == 2]
    assert sum(len(m.vertices) for m in meshes) == sum(model.mesh_vertnum[model.geom_dataid[g]] for g in visual)
    for m in meshes:
        posed = m.vertices @ data.xmat[m.body].reshape(3, 3).T + data.xpos[m.body]
        expected = []
        for g in visual:
            if model.geom_bodyid[g] == m.body and _geom_color(model, g) == m.color:
                mid = model.geom_dataid[g]
                v = model.mesh_vert[model.mesh_vertadr[mid]:model.mesh_vertadr[mid] + model.mesh_vertnum[mid]]
                expected.append(v @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g])
        assert np.abs(posed - np.concatenate(expected)).max() < 1e-5
        assert m.faces.max() < len(m.vertices)


def test_clustered_meshes_are_smaller_and_stay_on_the_original_surface():
    from scipy.spatial import cKDTree

    model = load_fr3()
    full, coarse = body_meshes(model, cell=0.0), body_meshes(model, cell=CELL)
    assert [(m.body, m.color) for m in full] == [(m.body, m.color) for m in coarse]
    assert sum(len(m.faces) for m in coarse) < 0.3 * sum(len(m.faces) for m in full)
    for a, b in zip(full, coarse):
        f = b.faces
        assert f.max() < len(b.vertices) and ((f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])).all()
        # a merged vertex is the mean of the vertices in its cell: within the cell's diagonal of one of them
        assert cKDTree(a.vertices).query(b.vertices)[0].max() <= CELL * np.sqrt(3) + 1e-6


def test_cluster_vertices_merges_points_of_one_cell():
    v = np.array([[0.0, 0, 0], [0.001, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    f = np.array([[0, 2, 3], [1, 2, 3], [0, 1, 2]], dtype=np.uint32)
    verts, faces = cluster_vertices(v, f, 0.01)
    assert len(verts) == 3 and len(faces) == 1  # the repeat and the collapsed face are gone
    assert np.allclose(sorted(verts[:, 0]), [0.0, 0.0005, 1.0])


def test_path_segments_join_consecutive_points():
    ee = np.arange(2 * 4 * 3, dtype=float).reshape(2, 4, 3)
    seg = path_segments(ee)
    assert seg.shape == (6, 2, 3)
    assert np.array_equal(seg[0], ee[0, :2]) and np.array_equal(seg[3], ee[1, :2])
    assert np.array_equal(seg[:, 1][:-1][[0, 1]], seg[:, 0][1:][[0, 1]])


def test_the_screenshot_composes_with_the_scene_it_is_given(tiny_runs, tmp_path, monkeypatch, capsys):  # noqa: F811
    """``explore --screenshot --obstacle ...`` hands the explorer the same constraints as serving would."""
    import motioncomp.explore.server as server

    seen = {}

    def fake_start(runs, **kw):
        seen.update(kw)
        raise MotioncompError("stopped before the browser")

    monkeypatch.setattr(server, "start_explorer", fake_start)
    argv = ["explore", *map(str, tiny_runs), "--screenshot", str(tmp_path / "shot.png"),
            "--obstacle", "sphere:0.5,0,0.3,0.03", "--table", "-0.05"]
    code, err = _cli(argv, capsys)
    assert code == 2 and "stopped before the browser" in err
    scene = seen["constraints"].scene
    assert [o.radius for o in scene.obstacles] == [0.03] and scene.table == -0.05
    assert not (tmp_path / "shot.png").exists()
