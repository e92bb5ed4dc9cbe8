"""Tiny inputs, good and bad, for tests/test_bad_input.py: built once per session by library calls."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np

HORIZON = 16  # two patches of the tiny preset


def _edit_config(src: Path, dst: Path, edit) -> Path:
    shutil.copytree(src, dst)
    cfg = json.loads((dst / "config.json").read_text())
    edit(cfg)
    (dst / "config.json").write_text(json.dumps(cfg))
    return dst


def _good(root: Path) -> dict[str, Path]:
    from motioncomp.commands.workflows import sample_to_file
    from motioncomp.data.generate import generate_demonstrations
    from motioncomp.diffusion.train import TrainConfig, train_policy
    from motioncomp.trajectories import save_trajectories

    f = {"data": root / "data", "run": root / "run", "traj": root / "traj.npz"}
    ts = generate_demonstrations("reach+x", 6, seed=0, horizon=HORIZON, dt=0.1, progress=False)
    save_trajectories(f["data"], ts)
    train_policy(f["data"], f["run"], TrainConfig(preset="tiny", steps=2, threads=1, device="cpu"), progress=False)
    sample_to_file(f["run"], f["traj"], n=2, sampler="ddim", steps=2, device="cpu", progress=False)
    return f


def _bad_sets(root: Path, good: Path) -> dict[str, Path]:
    """Trajectory sets that every command must reject on load."""
    from motioncomp.trajectories import load_trajectories

    ts = load_trajectories(good)
    f: dict[str, Path] = {}
    d = f["meta_list"] = root / "meta_list"
    d.mkdir()
    np.savez(d / "episodes.npz", q=ts.q)
    (d / "meta.json").write_text("[1, 2, 3]")
    f["npz_meta_list"] = root / "npz_meta_list.npz"
    np.savez(f["npz_meta_list"], q=ts.q, meta=np.array("[1, 2]"))
    d = f["old_L"] = root / "old_format_wrong_L"  # no metadata inside the arrays, meta.json says L=32
    d.mkdir()
    np.savez(d / "episodes.npz", q=ts.q, ee=ts.ee)
    (d / "meta.json").write_text(json.dumps({**ts.meta, "L": 32}))
    d = f["old_dof"] = root / "old_format_wrong_dof"
    d.mkdir()
    np.savez(d / "episodes.npz", q=ts.q)
    (d / "meta.json").write_text(json.dumps({"robot": {"dof": 6}}))
    d = f["stale_meta"] = root / "stale_meta"  # new arrays beside another set's meta.json (an interrupted write)
    shutil.copytree(good, d)
    (d / "meta.json").write_text(json.dumps({**ts.meta, "spec": "circle-yz"}))
    simple = {
        "labels3": dict(q=ts.q, label=np.arange(3)),
        "labels_str": dict(q=ts.q, label=np.array(["a"] * len(ts))),
        "six_joints": dict(q=ts.q[..., :6]),
        "empty": dict(q=np.zeros((0, HORIZON + 1, 7))),
        "one_state": dict(q=ts.q[:, :1]),
        "nan": dict(q=np.where(np.arange(7) == 3, np.nan, ts.q)),
        "complex": dict(q=ts.q.astype(np.complex128)),
        "strings": dict(q=np.full(ts.q.shape, "x")),
        "no_q": dict(x=ts.q),
        "outside_limits": dict(q=ts.q + 5.0),
        "one_traj": dict(q=ts.q[:1]),
        "horizon_odd": dict(q=np.concatenate([ts.q, ts.q[:, -1:]], axis=1)),
        "bad_ee": dict(q=ts.q, ee=np.zeros((2, 2, 3))),
    }
    for name, arrays in simple.items():
        f[name] = root / f"{name}.npz"
        np.savez(f[name], **arrays)
    f["not_npz"] = root / "not_npz.npz"
    f["not_npz"].write_text("not an archive")
    return f


def _arrays(root: Path, q0: np.ndarray) -> dict[str, Path]:
    """q0 files: strings, complex, text, wrong shape, NaN, outside the limits."""
    f = {}
    for name, a in {"q0_strings": np.array(["a", "b", "c", "d", "e", "f", "g"]),
                    "q0_complex": q0.astype(np.complex128), "q0_six": q0[:, :6], "q0_nan": q0 * np.nan,
                    "q0_outside": q0 + 5.0, "q0_3d": q0[None]}.items():
        f[name] = root / f"{name}.npy"
        np.save(f[name], a)
    f["q0_text"] = root / "q0_text.npy"
    f["q0_text"].write_text("0 0 0 0 0 0 0\n")
    f["q0_npz"] = root / "q0_npz.npy"
    with open(f["q0_npz"], "wb") as fh:
        np.savez(fh, a=q0)
    return f


def _runs(root: Path, run: Path) -> dict[str, Path]:
    """Run directories whose config.json contradicts itself or its weights."""
    f = {
        "run_patch0": _edit_config(run, root / "run_patch0", lambda c: c["model"].update(patch=0)),
        "run_T50": _edit_config(run, root / "run_T50", lambda c: c["schedule"].update(num_train_timesteps=50)),
        "run_h32": _edit_config(run, root / "run_h32", lambda c: c.update(horizon=32)),
        "run_model_h32": _edit_config(run, root / "run_model_h32", lambda c: (  # consistent, but not the weights'
            c["model"].update(horizon=32), c.update(horizon=32), c["dataset"]["meta"].update(L=32))),
        "run_list": _edit_config(run, root / "run_list", lambda c: c.update(model=[1, 2])),
    }
    broken = f["run_broken_weights"] = root / "run_broken_weights"
    shutil.copytree(run, broken)
    (broken / "model.safetensors").write_bytes(b"garbage")
    return f


def _output_fixtures(root: Path, f: dict[str, Path]) -> dict[str, Path]:
    """Inputs that outputs must stay out of: a LeRobot export, symlinks to inputs, a dataset inside a folder, and
    what an execute video must not replace (an MP4, a directory named like one)."""
    from motioncomp.export import export_trajectories

    g = {"lerobot": export_trajectories(f["data"], root / "lerobot"), "data_link": root / "data_link",
         "run_link": root / "run_link", "nested": root / "nest", "mp4": root / "clip.mp4", "mp4dir": root / "dir.mp4"}
    g["data_link"].symlink_to(f["data"])
    g["run_link"].symlink_to(f["run"])
    shutil.copytree(f["data"], g["nested"] / "data")
    g["nested_data"] = g["nested"] / "data"
    g["mp4"].write_bytes(b"\x00\x00\x00\x18ftypmp42")
    g["mp4dir"].mkdir()
    (g["mp4dir"] / "notes.txt").write_text("mine\n")
    return g


def build(root: Path) -> dict[str, Path]:
    """Every fixture under ``root``, by name."""
    f = _good(root)
    f |= _bad_sets(root, f["data"])
    from motioncomp.trajectories import load_trajectories

    f |= _arrays(root, load_trajectories(f["data"]).q0)
    f |= _runs(root, f["run"])
    f["afile"] = root / "afile.txt"
    f["afile"].write_text("hi\n")
    f["png"] = root / "existing.png"
    f["png"].write_bytes(b"\x89PNG\r\n\x1a\n")
    f["json"] = root / "existing.json"
    f["json"].write_text("{}\n")
    f["otherdir"] = root / "otherdir"
    f["otherdir"].mkdir()
    (f["otherdir"] / "notes.txt").write_text("mine\n")
    f["md"] = root / "notes.md"
    f["md"].write_text("# notes\n")
    f |= _output_fixtures(root, f)
    from bad_input_fixtures_more import build_more
    from bad_input_import import build_import
    from bad_input_reliability import build_reliability

    f |= build_more(root, f)
    f |= build_reliability(root, f)
    return f | build_import(root / "import", f)


def snapshot(root: Path) -> dict[str, str]:
    """Relative path -> content hash (directories: 'dir') of everything under ``root``.

    A ``.NAME.lock`` file is another case's claim on an output while it runs (cases run side by side), not
    an output, and is left out.
    """
    out = {}
    for p in sorted(root.rglob("*")):
        if p.name.startswith(".") and p.name.endswith(".lock"):
            continue
        rel = str(p.relative_to(root))
        out[rel] = "dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out
