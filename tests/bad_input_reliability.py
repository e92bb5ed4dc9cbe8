"""Bad inputs of issue 36 for tests/test_bad_input.py: scene, FIT.json, meta.json and run-config files that are too
deep, too long, too large, not regular or not JSON; booleans taken for numbers; LeRobot info.json; exports over
files that are not exports; ROS 2 topic names; diverged runs; train-many, --address, bench --levels, explore --out
and the scene flags of plot, evaluate and execute.

Files that :func:`bad_input_fixtures.snapshot` must not read (a FIFO, a symlink loop, sparse files of many MiB) lie
beside the snapshotted input folder, under ``special/``.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

SCENE = {"format": "motioncomp-scene", "version": 1, "obstacles": [], "table": None}
SPHERE = {"type": "sphere", "center": [0.5, 0.0, 0.5], "radius": 0.05}


def _deep(n: int = 100_000) -> str:
    return "[" * n + "]" * n


def _digits(key: str = "x") -> str:
    return '{"%s": %s}' % (key, "7" * 5000)


def _scenes(root: Path) -> dict[str, Path]:
    texts = {
        "scene_deep": _deep(), "scene_digits": '{"format": "motioncomp-scene", "version": 1, "table": {"height": '
                                                + "1" * 5000 + "}}",
        "scene_inf": json.dumps({**SCENE, "obstacles": [{**SPHERE, "radius": float("inf")}]}),
        "scene_bool_radius": json.dumps({**SCENE, "obstacles": [{**SPHERE, "radius": True}]}),
        "scene_bool_center": json.dumps({**SCENE, "obstacles": [{**SPHERE, "center": [0.5, True, 0.5]}]}),
        "scene_bool_version": json.dumps({**SCENE, "version": True}),
        "scene_bool_table": json.dumps({**SCENE, "table": {"height": False}}),
    }
    f = {}
    for name, text in texts.items():
        f[name] = root / f"{name}.json"
        f[name].write_text(text)
    f["scene_latin1"] = root / "scene_latin1.json"
    f["scene_latin1"].write_bytes('{"format": "motioncomp-scène"}'.encode("latin-1"))
    f["scene_dir"] = root / "scene_dir.json"
    f["scene_dir"].mkdir()
    return f


def _documents(root: Path, f: dict[str, Path]) -> dict[str, Path]:
    """FIT.json, meta.json and config.json documents too deep or with a number too long to read."""
    g = {"fit_deep": root / "fit_deep.json", "fit_digits": root / "fit_digits.json"}
    g["fit_deep"].write_text(_deep())
    g["fit_digits"].write_text(_digits("weights"))
    for name, text in (("meta_deep", _deep()), ("meta_digits", _digits("n"))):
        g[name] = root / name
        shutil.copytree(f["data"], g[name])
        (g[name] / "meta.json").write_text(text)
    for name, edit in (("run_config_deep", _deep()), ("run_config_digits", _digits("format")), ("run_config_dir", None)):
        g[name] = root / name
        shutil.copytree(f["run"], g[name])
        (g[name] / "config.json").unlink()
        if edit is None:
            (g[name] / "config.json").mkdir()
        else:
            (g[name] / "config.json").write_text(edit)
    g["run_diverged"] = root / "run_diverged"
    shutil.copytree(f["run"], g["run_diverged"])
    (g["run_diverged"] / "diverged.json").write_text(json.dumps({"reason": "training diverged at step 25: loss nan",
                                                                 "step": 25}))
    return g


def _lerobot(root: Path, f: dict[str, Path]) -> dict[str, Path]:
    """LeRobot exports with an info.json that is not JSON, lacks its features, or says "fps": true."""
    g = {}
    for name in ("lr_info_corrupt", "lr_info_nofeatures", "lr_fps_true"):
        g[name] = root / name
        shutil.copytree(f["lerobot"], g[name])
    info = g["lr_info_nofeatures"] / "meta" / "info.json"
    info.write_text(json.dumps({k: v for k, v in json.loads(info.read_text()).items() if k != "features"}))
    (g["lr_info_corrupt"] / "meta" / "info.json").write_text('{"codebase_version": "v3.0",')
    info = g["lr_fps_true"] / "meta" / "info.json"
    info.write_text(json.dumps({**json.loads(info.read_text()), "fps": True}))
    (g["lr_fps_true"] / "meta" / "motioncomp.json").unlink()  # so the reader takes dt from fps
    return g


def _not_exports(root: Path, f: dict[str, Path]) -> dict[str, Path]:
    g = {"user_csv": root / "user.csv", "text_mcap": root / "notes.mcap", "set_npz": root / "set.npz"}
    g["user_csv"].write_text("episode,t,q1\n0,0.0,0.1\n")
    g["text_mcap"].write_text("not a bag\n")
    shutil.copy(f["traj"], g["set_npz"])
    return g


def _special(root: Path, data: Path) -> dict[str, Path]:
    """Outside the snapshotted folder: a FIFO, a symlink loop, sparse files over each reader's limit."""
    root.mkdir(parents=True, exist_ok=True)
    g = {"fifo": root / "scene.fifo", "loop": root / "loop_a"}
    os.mkfifo(g["fifo"])
    (root / "loop_b").symlink_to(g["loop"])
    g["loop"].symlink_to(root / "loop_b")
    for name, mib in (("scene_huge", 17), ("fit_huge", 17)):
        g[name] = root / f"{name}.json"
        with open(g[name], "wb") as fh:
            fh.truncate(mib << 20)
    g["meta_fifo"], g["meta_huge"] = root / "meta_fifo", root / "meta_huge"
    for d in (g["meta_fifo"], g["meta_huge"]):
        shutil.copytree(data, d)
        (d / "meta.json").unlink()
    os.mkfifo(g["meta_fifo"] / "meta.json")
    with open(g["meta_huge"] / "meta.json", "wb") as fh:
        fh.truncate(65 << 20)
    return g


def build_reliability(root: Path, f: dict[str, Path]) -> dict[str, Path]:
    """Every fixture of this module; ``root`` is the snapshotted input folder, ``f`` the fixtures built so far."""
    d = root / "reliability"
    d.mkdir()
    return {**_scenes(d), **_documents(d, f), **_lerobot(d, f), **_not_exports(d, f),
            **_special(root.parent / "special", f["data"])}


_S = "sample {run} --n 2 --out {out}/x.npz --scene"
RELIABILITY_CASES = [
    # scene files: too deep, too long a number, not regular, too large, not UTF-8, booleans, Infinity
    *[(f"sample-{name.replace('_', '-')}", f"{_S} {{{name}}}", needle) for name, needle in (
        ("scene_deep", "nested too deeply"), ("scene_digits", "too many digits"), ("fifo", "is a FIFO"),
        ("scene_dir", "is a directory, not a regular file"), ("scene_huge", "over the 16 MiB limit"),
        ("scene_latin1", "not UTF-8"), ("scene_inf", "got inf"), ("scene_bool_radius", "radius must be a number, got true"),
        ("scene_bool_center", "center must be 3 numbers"), ("scene_bool_version", "unsupported scene version True"),
        ("scene_bool_table", "table height must be a number, got false"), ("loop", "cannot resolve"))],
    ("sample-scene-dev-zero", f"{_S} /dev/zero", "is a character device, not a regular file"),
    ("compose-scene-dev-zero", "compose {run} {run} --n 2 --out {out}/x.npz --scene /dev/zero", "character device"),
    # a symlink loop as any command's input path
    ("plot-input-loop", "plot {loop} --out {out}/p.png", "cannot resolve"),
    ("train-input-loop", "train {loop} --out {out}/r --preset tiny", "cannot resolve"),
    ("exec-input-loop", "execute {loop} --out {out}/e.npz", "cannot resolve"),
    # FIT.json, meta.json and config.json read with a limit, parsed with one-line errors
    *[(f"compose-{name.replace('_', '-')}", f"compose {{run}} {{run}} --weights-from {{{name}}} --out {{out}}/c.npz "
       "--device cpu", needle) for name, needle in (
        ("fit_deep", "nested too deeply"), ("fit_digits", "too many digits"), ("fit_huge", "over the 16 MiB limit"))],
    ("compose-fit-dev-zero", "compose {run} {run} --weights-from /dev/zero --out {out}/c.npz", "character device"),
    ("plot-meta-deep", "plot {meta_deep} --out {out}/p.png", "nested too deeply"),
    ("train-meta-digits", "train {meta_digits} --out {out}/r --preset tiny", "too many digits"),
    ("plot-meta-fifo", "plot {meta_fifo} --out {out}/p.png", "is a FIFO"),
    ("eval-meta-huge", "evaluate {meta_huge} {data}", "over the 64 MiB limit"),
    ("sample-config-deep", "sample {run_config_deep} --n 2 --out {out}/x.npz", "nested too deeply"),
    ("sample-config-digits", "sample {run_config_digits} --n 2 --out {out}/x.npz", "too many digits"),
    ("sample-config-dir", "sample {run_config_dir} --n 2 --out {out}/x.npz", "is a directory, not a regular file"),
    # LeRobot info.json
    ("plot-lr-info-corrupt", "plot {lr_info_corrupt} --out {out}/p.png", "corrupt JSON file"),
    ("eval-lr-info-nofeatures", "evaluate {lr_info_nofeatures} {data}", "'codebase_version' and a 'features' object"),
    ("plot-lr-fps-true", "plot {lr_fps_true} --out {out}/p.png", "'fps' must be a positive number, got true"),
    # export --overwrite replaces only our own exports
    ("export-csv-over-user-csv", "export {data} --format csv --out {user_csv} --overwrite", "not a motioncomp csv export"),
    ("export-csv-over-user-csv-plain", "export {data} --format csv --out {user_csv}", "not replacing it"),
    ("export-ros2-over-text", "export {data} --format ros2 --out {text_mcap} --overwrite", "not a motioncomp ros2 export"),
    ("export-npz-over-set", "export {data} --format npz --out {set_npz} --overwrite", "not a motioncomp npz export"),
    # ROS 2 topic names
    *[(f"export-topic-{tag}", f"export {{data}} --format ros2 --out {{out}}/b.mcap --topic {topic}", needle)
      for tag, topic, needle in (("double-slash", "/a//b", "empty token"), ("non-ascii", "/bé", "ASCII"),
                                 ("root", "/", "not a valid ROS 2 topic name"), ("digit", "/arm/1x", "starts with a digit"),
                                 ("relative", "arm", "must start with '/'"), ("trailing", "/arm/", "must start with '/'"))],
    # a run whose training diverged
    ("sample-diverged", "sample {run_diverged} --n 2 --out {out}/x.npz", "training diverged at step 25: loss nan"),
    ("compose-diverged", "compose {run} {run_diverged} --n 2 --out {out}/x.npz", "training diverged at step 25"),
    ("export-onnx-diverged", "export {run_diverged} --format onnx --out {out}/o", "training diverged"),
    # train-many, --address, bench --levels
    ("many-out-in-dataset", "train-many {data} --out {data}/lib --preset smoke", "inside the input SPEC"),
    ("many-out-is-dataset-name", "train-many reach+x --out {data} --preset smoke", "the train-many library is never"),
    ("many-two-datasets-one-name", "train-many {data} {nested_data} --out {out}/s --preset smoke",
     "two skills would be called 'data'"),
    ("repro-address-port", "reproduce --preset smoke --out {out}/r --executor ray --address 127.0.0.1:99999",
     "port 99999 is not a TCP port"),
    ("many-address-port", "train-many reach+x --out {out}/s --preset smoke --executor ray --address 127.0.0.1:0",
     "port 0 is not a TCP port"),
    ("bench-levels-twice", "bench --quick --levels 10 10 --out {out}/b.md", "names 10 more than once"),
    # explore --out that Save would refuse
    ("explore-out-outside", "explore {run} --port 18771 --save-dir {otherdir} --out ../x.npz", "leaves the save directory"),
    ("explore-out-absolute", "explore {run} --port 18772 --save-dir {otherdir} --out /tmp/x.npz",
     "relative to the save directory"),
    ("explore-out-suffix", "explore {run} --port 18773 --save-dir {otherdir} --out x.txt", "name it *.npz"),
    # the scene flags of plot, evaluate and execute
    ("plot-obstacle-nan", "plot {data} --out {out}/p.png --obstacle sphere:0.5,0,0.5,nan", "finite"),
    ("plot-scene-missing", "plot {data} --out {out}/p.png --scene {out}/none.json", "scene file not found"),
    ("plot-out-is-scene", "plot {data} --out {png} --scene {png} --overwrite", "is the input --scene"),
    ("eval-scene-deep", "evaluate {data} {traj} --scene {scene_deep}", "nested too deeply"),
    ("eval-json-is-scene", "evaluate {data} {traj} --scene {json} --json {json} --overwrite", "is the input --scene"),
    ("eval-table-inf", "evaluate {data} {traj} --table inf", "--table must be a finite"),
    ("exec-obstacle-cone", "execute {traj} --out {out}/e.npz --obstacle cone:1,2,3", "expected sphere"),
    ("exec-obstacle-at-start", "execute {data} --out {out}/e.npz --obstacle sphere:0.5,0,0.5,0.05",
     "already intersects the arm at the start state"),
]
