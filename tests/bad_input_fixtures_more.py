"""More bad inputs for tests/test_bad_input.py: LeRobot exports, FIT.json and results.json files, swapped weights.

Built once per session by :func:`build_more` from the good fixtures of ``bad_input_fixtures.py``.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

DATA_FILE = "data/chunk-000/file-000.parquet"


def _variant(src: Path, dst: Path, table=None, info=None, meta=None, drop_meta: bool = False) -> Path:
    import pyarrow.parquet as pq

    shutil.copytree(src, dst)
    if table is not None:
        pq.write_table(table(pq.read_table(dst / DATA_FILE)), dst / DATA_FILE)
    for name, edit in (("info.json", info), ("motioncomp.json", meta)):
        if edit is not None:
            path = dst / "meta" / name
            path.write_text(json.dumps(edit(json.loads(path.read_text()))))
    if drop_meta:
        (dst / "meta" / "motioncomp.json").unlink()
    return dst


def _lerobot(root: Path, data: Path) -> dict[str, Path]:
    """A LeRobot export of ``data`` and copies broken in one way each (columns, info.json, motioncomp.json)."""
    import pyarrow as pa

    from motioncomp.export.lerobot import write_lerobot
    from motioncomp.trajectories import load_trajectories

    good = root / "lerobot"
    if not good.exists():  # the output fixtures may have written the same export already
        write_lerobot(load_trajectories(data), good)
    f32 = pa.list_(pa.float32())

    def state(t, rows, type=f32):
        return t.set_column(t.column_names.index("observation.state"), "observation.state", pa.array(rows, type=type))

    def rows(t):
        return [list(r) for r in t.column("observation.state").to_pylist()]

    def ragged(t):
        r = rows(t)
        r[3], r[10] = r[3][:6], r[10] + [0.0]
        return state(t, r)

    def put(d, key, value):
        return {**d, key: value}

    tables = {
        "lr_state_str": lambda t: state(t, [[str(v) for v in r] for r in rows(t)], pa.list_(pa.string())),
        "lr_state_nan": lambda t: state(t, [[float("nan")] * 7 if i == 5 else r for i, r in enumerate(rows(t))]),
        "lr_state_six": lambda t: state(t, [r[:6] for r in rows(t)]),
        "lr_state_ragged": ragged,
        "lr_state_scalar": lambda t: state(t, [r[0] for r in rows(t)], pa.float32()),
        "lr_state_null": lambda t: state(t, [None if i == 2 else r for i, r in enumerate(rows(t))]),
        "lr_state_inner_null": lambda t: state(t, [[None] + r[1:] if i == 2 else r for i, r in enumerate(rows(t))]),
        "lr_episode_str": lambda t: t.set_column(t.column_names.index("episode_index"), "episode_index",
                                                 pa.array([str(v) for v in t.column("episode_index").to_pylist()])),
        "lr_frame_float": lambda t: t.set_column(t.column_names.index("frame_index"), "frame_index",
                                                 pa.array([v + 0.5 for v in t.column("frame_index").to_pylist()])),
    }
    f = {name: _variant(good, root / name, table=edit) for name, edit in tables.items()}
    infos = {
        "lr_feat_str": lambda i: put(i, "features", {**i["features"], "observation.state": "float32"}),
        "lr_shape_str": lambda i: put(i, "features", {**i["features"], "observation.state": {"shape": "7"}}),
        "lr_total_frames": lambda i: put(i, "total_frames", 5),
        "lr_total_episodes": lambda i: put(i, "total_episodes", 99),
    }
    f |= {name: _variant(good, root / name, info=edit) for name, edit in infos.items()}
    metas = {"lr_meta_n": lambda m: put(m, "n", 99), "lr_meta_L": lambda m: put(m, "L", 99),
             "lr_meta_dof": lambda m: put(m, "robot", {"dof": 6}), "lr_meta_list": lambda m: [1, 2]}
    f |= {name: _variant(good, root / name, meta=edit) for name, edit in metas.items()}
    f["lr_tasks_corrupt"] = _variant(good, root / "lr_tasks_corrupt", drop_meta=True)
    (f["lr_tasks_corrupt"] / "meta" / "tasks.parquet").write_bytes(b"not parquet")
    f["lr_task_big"] = _variant(good, root / "lr_task_big", drop_meta=True, table=lambda t: t.set_column(
        t.column_names.index("task_index"), "task_index", pa.array(np.full(t.num_rows, 10**6, dtype=np.int64))))
    f["lerobot"] = good
    return f


def _fits(root: Path, run: Path) -> dict[str, Path]:
    """FIT.json files for ``run`` twice: the right hashes, and one field broken in each."""
    from motioncomp.fit.policies import FIT_FORMAT, content_hash

    entry = {"run": str(run.resolve()), "sha256": content_hash(run)}
    good = {"format": FIT_FORMAT, "mode": "blend", "weights": [0.5, 0.5], "policies": [entry, entry]}
    edits = {"fit_w_str": {"weights": ["a", "b"]}, "fit_w_null": {"weights": None}, "fit_w_nested": {"weights": [[1], [2]]},
             "fit_w_bool": {"weights": [True, False]}, "fit_no_w": {"weights": ...}, "fit_no_p": {"policies": ...},
             "fit_p_str": {"policies": "x"}, "fit_p_ints": {"policies": [1, 2]}, "fit_mode": {"mode": 3},
             "fit_count": {"weights": [1.0]}, "fit_w_big": {"weights": [1e308, 1e308]}}
    f = {}
    for name, edit in edits.items():
        doc = {k: v for k, v in {**good, **edit}.items() if v is not ...}
        f[name] = root / f"{name}.json"
        f[name].write_text(json.dumps(doc))
    return f


def _results(root: Path) -> dict[str, Path]:
    """reproduce output dirs whose results.json breaks the documented layout."""
    docs = {"res_list": [1, 2], "res_exp_list": {"experiments": [1]}, "res_exp_str": {"experiments": {"a": "x"}},
            "res_tables": {"experiments": {"a": {"tables": "x"}}},
            "res_rows": {"experiments": {"a": {"tables": [{"columns": ["a"], "rows": 3}]}}},
            "res_holds": {"experiments": {"a": {"claims": [{"claim": "c", "holds": "yes"}]}}},
            "res_claim": {"experiments": {"a": {"claims": [{"claim": 3}]}}},
            "res_ours": {"experiments": {"a": {"claims": [{"claim": "c", "ours": {"value": "x", "low": 1, "high": 2}}]}}},
            "res_timings": {"meta": {"timings": {"a": "x"}}}, "res_meta": {"meta": [1]}}
    f = {}
    for name, doc in docs.items():
        f[name] = root / name
        f[name].mkdir()
        (f[name] / "results.json").write_text(json.dumps(doc))
    return f


def _swapped(root: Path, data: Path, run: Path) -> dict[str, Path]:
    """``run``'s config beside the weights of a v-parameterised run and of a sine run; configs too big to build."""
    from motioncomp.diffusion.train import TrainConfig, train_policy

    f = {}
    for name, kw in (("param_v", {"parameterisation": "v"}), ("rep_sine", {"representation": "sine:12"})):
        other = root / f"run_{name}_src"
        train_policy(data, other, TrainConfig(preset="tiny", steps=1, threads=1, device="cpu", **kw), progress=False)
        f[f"run_{name}"] = root / f"run_{name}"
        shutil.copytree(run, f[f"run_{name}"])
        shutil.copy(other / "model.safetensors", f[f"run_{name}"] / "model.safetensors")
    for name, edit in (("hidden_huge", {"hidden": 2**40, "heads": 2}), ("mlp_nan", {"mlp_ratio": float("nan")})):
        f[f"run_{name}"] = root / f"run_{name}"
        shutil.copytree(run, f[f"run_{name}"])
        cfg = json.loads((run / "config.json").read_text())
        cfg["model"].update(edit)
        (f[f"run_{name}"] / "config.json").write_text(json.dumps(cfg))
    return f


def _contradicting_n(root: Path, data: Path) -> dict[str, Path]:
    """A .npz and a dataset dir whose metadata n contradicts their arrays."""
    from motioncomp.trajectories import load_trajectories

    ts = load_trajectories(data)
    f = {"npz_meta_n": root / "npz_meta_n.npz", "dir_meta_n": root / "dir_meta_n"}
    np.savez(f["npz_meta_n"], q=ts.q, meta=np.array(json.dumps({**ts.meta, "n": 99})))
    f["dir_meta_n"].mkdir()
    np.savez(f["dir_meta_n"] / "episodes.npz", q=ts.q)
    (f["dir_meta_n"] / "meta.json").write_text(json.dumps({**ts.meta, "n": 99}))
    return f


def build_more(root: Path, f: dict[str, Path]) -> dict[str, Path]:
    """Every fixture of this module under ``root``, given the good ones ``f`` (data, run)."""
    out = _lerobot(root, f["data"]) | _fits(root, f["run"]) | _results(root)
    return out | _swapped(root, f["data"], f["run"]) | _contradicting_n(root, f["data"])
