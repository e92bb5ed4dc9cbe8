"""Path plots: PNG output, colours by label, shared limits, panels, CLI on sets with and without ee."""

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.image import imread

from motioncomp.cli.main import main
from motioncomp.data.spec import parse_spec
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet, save_trajectories
from motioncomp.viz.paths import draw_paths, path_limits, plot_paths


def synthetic_set(spec="reach+x|circle-yz|shake+z", n=9, seed=0, offset=(0.45, 0.0, 0.5)):
    """Analytic ee paths (no IK): enough for plotting."""
    sp = parse_spec(spec)
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, 65)
    labels, params, ee = [], [], []
    for i in range(n):
        label = i % len(sp.parts)
        p = sp.sample_params(label, rng)
        labels.append(label)
        params.append(p)
        ee.append(np.asarray(offset) + rng.uniform(-0.05, 0.05, 3) + sp.displacement(s, label, p))
    q = np.zeros((n, 65, 7))
    return TrajectorySet(q, np.stack(ee), np.array(labels), np.stack(params),
                         {"spec": sp.canonical, "label_names": sp.names})


def test_plot_writes_png_with_four_panels(tmp_path):
    out = plot_paths(synthetic_set(), tmp_path / "a.png", title="demo")
    img = imread(out)
    assert img.ndim == 3 and img.shape[1] > 3 * img.shape[0]  # one wide row: 3-D + 3 projections
    assert img[..., :3].std() > 0.05  # not blank


def test_panels_stack_rows_with_shared_limits(tmp_path):
    a, b = synthetic_set(seed=0), synthetic_set(seed=1, offset=(0.45, 0.3, 0.5))
    one = imread(plot_paths(a, tmp_path / "one.png"))
    two = imread(plot_paths([a, b], tmp_path / "two.png", names=["A", "B"]))
    assert two.shape[1] == one.shape[1] and two.shape[0] == pytest.approx(2 * one.shape[0], rel=0.05)
    lim = path_limits([a.ee, b.ee])
    widths = lim[:, 1] - lim[:, 0]
    np.testing.assert_allclose(widths, widths[0])  # a cube: equal aspect
    assert np.all(lim[:, 0] <= np.minimum(a.ee.min((0, 1)), b.ee.min((0, 1))))
    assert np.all(lim[:, 1] >= np.maximum(a.ee.max((0, 1)), b.ee.max((0, 1))))
    with pytest.raises(MotioncompError):
        plot_paths([a, b], tmp_path / "x.png", names=["only one"])


def test_draw_paths_colours_by_label_and_marks_starts():
    ts = synthetic_set(n=9)
    fig = Figure()
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(1, 4, 1, projection="3d")] + [fig.add_subplot(1, 4, k) for k in (2, 3, 4)]
    draw_paths(axes, ts)
    for ax in axes[1:]:
        lines = ax.get_lines()
        assert len(lines) == len(ts)
        colours = [to_hex(line.get_color()) for line in lines]
        assert len(set(colours)) == 3  # three labels
        for lab in range(3):  # one colour per label
            assert len({c for c, l in zip(colours, ts.label) if l == lab}) == 1
        starts = ax.collections[0].get_offsets()
        assert len(starts) == len(ts)
        assert ax.get_aspect() == 1.0
    legend = axes[-1].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ts.meta["label_names"]


def test_cli_plot_dir_and_npz_without_ee(tmp_path, capsys):
    ts = synthetic_set()
    save_trajectories(tmp_path / "ds", ts)
    main(["plot", str(tmp_path / "ds"), "--out", str(tmp_path / "ds.png")])
    assert imread(tmp_path / "ds.png").shape[0] > 100
    # a set without ee (e.g. policy samples): the plot falls back to forward kinematics of q
    pytest.importorskip("motioncomp.robot.kinematics")
    from motioncomp.robot.fr3 import home_qpos

    q = np.repeat(home_qpos()[None, None], 65, axis=1) + np.linspace(0, 0.3, 65)[None, :, None]
    save_trajectories(tmp_path / "samples.npz", TrajectorySet(np.concatenate([q, -q + 2 * home_qpos()])))
    main(["plot", str(tmp_path / "samples.npz"), "--out", str(tmp_path / "s.png")])
    assert (tmp_path / "s.png").stat().st_size > 1000
    with pytest.raises(SystemExit) as e:
        main(["plot", str(tmp_path / "missing"), "--out", str(tmp_path / "m.png")])
    assert e.value.code == 2 and "no trajectory set" in capsys.readouterr().err


def _axes():
    fig = Figure()
    FigureCanvasAgg(fig)
    return [fig.add_subplot(1, 4, 1, projection="3d")] + [fig.add_subplot(1, 4, k) for k in (2, 3, 4)]


def test_the_scene_a_set_records_is_drawn_with_its_paths(tmp_path):
    from motioncomp.scene import Box, Scene, Sphere, scene_to_dict

    plain = synthetic_set(n=3)
    scene = Scene((Sphere((0.45, 0.0, 0.5), 0.04), Box((0.5, 0.1, 0.45), (0.03, 0.02, 0.01))), table=0.4)
    with_scene = TrajectorySet(plain.q, plain.ee, plain.label, plain.params,
                               {**plain.meta, "constraints": {"scene": scene_to_dict(scene)}})
    bare, drawn = _axes(), _axes()
    draw_paths(bare, plain)
    draw_paths(drawn, with_scene)
    assert [len(ax.patches) for ax in bare[1:]] == [0, 0, 0]
    assert [len(ax.patches) for ax in drawn[1:]] == [2, 3, 3]  # sphere + box; the table band in xz, yz
    assert len(drawn[0].collections) == len(bare[0].collections) + 3  # two obstacle hulls and the table square
    circle, box = drawn[1].patches  # xy: the sphere's circle, the box's outline
    assert circle.center == (0.45, 0.0) and circle.radius == 0.04
    xy = box.get_xy()
    np.testing.assert_allclose([xy[:, 0].min(), xy[:, 0].max(), xy[:, 1].min(), xy[:, 1].max()],
                               [0.47, 0.53, 0.08, 0.12], atol=1e-12)
    assert plot_paths(with_scene, tmp_path / "s.png").exists()
