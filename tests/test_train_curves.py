"""Training curves: ``train`` writes TensorBoard event files that TensorBoard's own reader reads back with the same
loss, validation loss and learning rate as log.jsonl (plus gradient norm and samples/s); a resumed run continues them,
``--no-tensorboard`` writes none."""

import json

import pytest

from cli_helpers import run_cli
from motioncomp.data.generate import generate_demonstrations
from motioncomp.diffusion.train import TrainConfig, train_policy
from motioncomp.diffusion.train_curves import CURVES_DIR, read_curves
from motioncomp.trajectories import save_trajectories

pytest.importorskip("tensorboard")


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    path = tmp_path_factory.mktemp("curves") / "data"
    save_trajectories(path, generate_demonstrations("reach+x", 6, seed=0, horizon=16, dt=0.1, progress=False))
    return path


def config(steps):
    return TrainConfig(preset="tiny", steps=steps, batch_size=4, threads=1, device="cpu", log_every=2, val_every=4,
                       warmup=3)


def test_the_curves_are_the_log_read_back_with_tensorboards_reader(data, tmp_path):
    run = tmp_path / "run"
    train_policy(data, run, config(4), progress=False)
    train_policy(data, run, config(6), progress=False, resume=True)  # a second event file continues the curves
    log = [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]
    curves = read_curves(run)
    assert set(curves) == {"loss/train", "loss/val", "lr", "grad_norm", "samples_per_s"}
    assert [s for s, _ in curves["loss/train"]] == [r["step"] for r in log] == [2, 4, 6]
    for name, key in (("loss/train", "loss"), ("lr", "lr")):
        assert [v for _, v in curves[name]] == pytest.approx([r[key] for r in log], rel=1e-6)  # float32 in the event
    assert curves["loss/val"] == [(r["step"], pytest.approx(r["val_loss"], rel=1e-6)) for r in log if "val_loss" in r]
    assert all(v > 0 for _, v in curves["grad_norm"] + curves["samples_per_s"])
    assert len(list((run / CURVES_DIR).iterdir())) == 2


def test_no_tensorboard_writes_none_and_a_fresh_start_drops_old_curves(data, tmp_path, capsys):
    run = tmp_path / "run"
    args = ["train", str(data), "--out", str(run), "--preset", "tiny", "--steps", "2", "--batch-size", "4",
            "--threads", "1", "--device", "cpu", "--no-progress"]
    assert run_cli(args + ["--no-tensorboard"], capsys)[0] == 0
    assert (run / "model.safetensors").is_file() and not (run / CURVES_DIR).exists()
    train_policy(data, tmp_path / "two", config(4), progress=False)
    train_policy(data, tmp_path / "two", config(2), progress=False, overwrite=True)
    assert [s for s, _ in read_curves(tmp_path / "two")["loss/train"]] == [2]  # the first run's 2, 4 are gone


def test_the_loss_curves_figure_has_a_panel_per_run(data, tmp_path):
    from PIL import Image

    from motioncomp.runtime.errors import MotioncompError
    from motioncomp.viz.curves import plot_loss_curves

    for name in ("a", "b"):
        train_policy(data, tmp_path / name, config(4), progress=False, tensorboard=False)
    png = plot_loss_curves({"reach a": tmp_path / "a", "reach b": tmp_path / "b"}, tmp_path / "curves.png")
    assert Image.open(png).size == (520, 200)  # two 2.6 x 2.0 in panels at 100 dpi
    with pytest.raises(MotioncompError, match="has no training log"):
        plot_loss_curves({"none": tmp_path}, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()
