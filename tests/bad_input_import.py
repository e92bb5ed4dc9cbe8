"""Bad recordings for ``motioncomp import`` (tests/test_bad_input.py): CSV text and columns, .npz arrays and
LeRobot datasets broken one way each, and the cases that feed them to the console entry point."""

from __future__ import annotations

import gzip
import json
import shutil
from pathlib import Path

import numpy as np

JOINTS = [f"joint_{j}" for j in range(1, 8)]
Q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])  # the FR3's home pose


def _rows(n: int = 6, move: float = 0.02) -> list[list[str]]:
    return [[repr(0.1 * k)] + [repr(float(v) + move * k) for v in Q] for k in range(n)]


def _csv(rows, header=("time", *JOINTS), sep=",") -> str:
    return "\n".join([sep.join(header)] + [sep.join(r) for r in rows]) + "\n"


def _texts() -> dict[str, str | bytes]:
    good = _rows()
    edit = lambda k, col, value: [r if i != k else r[:col] + [value] + r[col + 1:] for i, r in enumerate(good)]  # noqa
    return {
        "csv_latin1": _csv(good, ("zeit_é", *JOINTS)).encode("latin-1"),
        "csv_binary": b"time,joint_1\x00\x01\x02\xff" * 8,
        "csv_empty": "",
        "csv_header_only": _csv([]),
        "csv_one_row": _csv(good[:1]),
        "csv_repeated_time": _csv(edit(3, 0, good[2][0])),
        "csv_nan_joint": _csv(edit(2, 3, "nan")),
        "csv_text": _csv(edit(4, 5, "n/a")),
        "csv_dup_column": _csv(good, ("time", "joint_1", "joint_1", *JOINTS[2:])),
        "csv_nan_episode": _csv([["0" if k != 3 else "nan"] + r for k, r in enumerate(good)], ("episode", "time", *JOINTS)),
        "csv_degrees": _csv([[r[0]] + [repr(float(v) * 57.3) for v in r[1:]] for r in good]),
        "csv_no_time": _csv(good, ("clock", *JOINTS)),
        "csv_six": _csv([r[:7] for r in good], ("time", *JOINTS[:6])),
        "csv_ragged": _csv(good[:3]) + ",".join(good[3] + ["1.0"]) + "\n",
        "csv_still": _csv([[repr(0.1 * k)] + [repr(float(v)) for v in Q] for k in range(20)]),
        "csv_short_moves": _csv(_rows(4, 0.05) + [[repr(0.3 + 0.1 * k)] + _rows(4, 0.05)[-1][1:] for k in range(1, 4)]),
        "csv_outside": _csv([[r[0]] + r[1:4] + ["0.0"] + r[5:] if k < 2 else r for k, r in enumerate(good)]),
        "csv_one_column": "time\n0.0\n0.1\n",
        "csv_semicolon_text": _csv(edit(1, 2, "1,5"), sep=";"),
    }


def _npzs(root: Path) -> dict[str, Path]:
    q = np.array([[float(v) + 0.02 * k for v in Q] for k in range(6)])
    arrays = {
        "npz_strings": dict(q=q.astype(str)), "npz_structured": dict(q=np.zeros(6, dtype=[("a", float), ("b", float)])),
        "npz_complex": dict(q=q.astype(np.complex128)), "npz_t_shape": dict(q=q, t=np.arange(4.0)),
        "npz_t_strings": dict(q=q, t=np.array(["a"] * 6)), "npz_dt_vector": dict(q=q, dt=np.array([0.1, 0.1])),
        "npz_dt_zero": dict(q=q, dt=np.array(0.0)), "npz_dt_string": dict(q=q, dt=np.array("0.1")),
        "npz_meta_dt_text": dict(q=q[None], meta=np.array(json.dumps({"dt": "fast"}))),
        "npz_degrees": dict(q=np.degrees(q), dt=np.array(0.1)),
    }
    f = {}
    for name, a in arrays.items():
        f[name] = root / f"{name}.npz"
        np.savez(f[name], **a)
    f["npz_is_npy"] = root / "npz_is_npy.npz"
    with open(f["npz_is_npy"], "wb") as fh:
        np.save(fh, q)
    f["npz_pk_garbage"] = root / "npz_pk_garbage.npz"
    f["npz_pk_garbage"].write_bytes(b"PK\x03\x04" + b"\x00garbage" * 20)
    return f


def _lerobots(root: Path, good: Path) -> dict[str, Path]:
    import pyarrow as pa
    from bad_input_fixtures_more import _variant

    def five(t):
        r = [list(x) for x in t.column("observation.state").to_pylist()]
        r[3] = r[3][:5]
        return t.set_column(t.column_names.index("observation.state"), "observation.state",
                            pa.array(r, type=pa.list_(pa.float32())))

    f = {"lr_state_five": _variant(good, root / "lr_state_five", table=five)}
    f["lr_info_invalid"] = _variant(good, root / "lr_info_invalid")
    (f["lr_info_invalid"] / "meta" / "info.json").write_text('{"codebase_version": "v3.0", "features": {')
    f["lr_parquet_dir"] = _variant(good, root / "lr_parquet_dir")
    data = f["lr_parquet_dir"] / "data" / "chunk-000"
    shutil.rmtree(data)
    (data / "file-000.parquet").mkdir(parents=True)
    (data / "file-000.parquet" / "part.txt").write_text("not a table\n")
    return f


def build_import(root: Path, f: dict[str, Path]) -> dict[str, Path]:
    """Every fixture of this module under ``root`` (``f``: the suite's others, for the LeRobot export)."""
    root.mkdir(parents=True, exist_ok=True)
    out = {}
    for name, text in _texts().items():
        out[name] = root / f"{name}.csv"
        (out[name].write_bytes if isinstance(text, bytes) else out[name].write_text)(text)
    t = np.linspace(0, 1, 11)
    out["ee_far"] = root / "ee_far.csv"  # 2.5 m in front of the base: out of the FR3's reach
    out["ee_far"].write_text("t,x,y,z\n" + "\n".join(f"{v!r},2.5,0.0,0.5" for v in t.tolist()) + "\n")
    out["ee_bad_quat"] = root / "ee_bad_quat.npz"
    np.savez(out["ee_bad_quat"], ee=np.tile([0.5, 0.0, 0.5], (11, 1)), quat=np.ones((11, 4)), t=t)
    out["csv_gz_corrupt"] = root / "csv_gz_corrupt.csv.gz"
    out["csv_gz_corrupt"].write_bytes(gzip.compress(_csv(_rows()).encode())[:40])
    (root / "no_csv_dir").mkdir()
    (root / "no_csv_dir" / "notes.md").write_text("no recordings here\n")
    out["no_csv_dir"] = root / "no_csv_dir"
    return out | _npzs(root) | _lerobots(root, f["lerobot"])


_I = "import {src} --out {{out}}/d"
IMPORT_CASES = [(f"import-{name.replace('_', '-')}", _I.format(src=f"{{{name}}}") + extra, needle) for name, extra, needle in (
    ("csv_latin1", "", "is not UTF-8 text: byte 0xe9 on line 1"),
    ("csv_binary", "", "binary data"),
    ("csv_empty", "", "got nothing"),
    ("csv_header_only", "", "a header only"),
    ("csv_one_row", "", "needs at least 2 frames"),
    ("csv_repeated_time", "", "not strictly increasing (0.2 s then 0.2 s"),
    ("csv_nan_joint", "", "joint 3 is nan at frame 2"),
    ("csv_text", "", "line 6, column 'joint_5': 'n/a' is not a number"),
    ("csv_dup_column", "", "column 'joint_1' appears 2 times"),
    ("csv_nan_episode", "", "episode id 'nan' in column 'episode' is not a finite number"),
    ("csv_degrees", "", "look like degrees; pass --units deg"),
    ("csv_no_time", "", "no time column"),
    ("csv_no_time", " --time-column zeit", "no column 'zeit' (--time-column)"),
    ("csv_six", "", "cannot tell which columns are the 7 joint positions"),
    ("csv_six", " --joint-columns joint_[1-7]", "selects 6 columns"),
    ("csv_six", " --joint-columns joint_[1-", "not a valid regular expression"),
    ("csv_six", " --joint-columns joint_1,joint_9", "no column 'joint_9'"),
    ("csv_ragged", "", "line 5 has 9 fields, the header 8"),
    ("csv_still", " --split-at-rest", "at rest throughout"),
    ("csv_short_moves", " --split-at-rest", "kept no motion"),
    ("csv_outside", "", "joint 4 = 0.0000 rad at t = 0.000 s is above the FR3's -0.1518"),
    ("csv_outside", " --trim --margin 5", "--margin must be between 0 and"),
    ("csv_one_column", "", "cannot tell how the columns are separated"),
    ("csv_semicolon_text", "", "'1,5' is not a number"),
    ("csv_gz_corrupt", "", "not a valid gzip file"),
    ("no_csv_dir", "", "holds no .csv recordings"),
    ("csv_text", " --format npz", "not an .npz archive: it looks like text (a CSV? pass --format csv)"),
    ("npz_strings", "", "must hold real numbers, not strings"),
    ("npz_structured", "", "not a structured dtype"),
    ("npz_complex", "", "not complex numbers"),
    ("npz_t_shape", "", "'t' has shape (4,)"),
    ("npz_t_strings", "", "'t' must hold real numbers"),
    ("npz_dt_vector", "", "'dt' must be one positive number"),
    ("npz_dt_zero", "", "'dt' must be one positive number"),
    ("npz_dt_string", "", "'dt' must hold real numbers"),
    ("npz_meta_dt_text", "", "'dt' must be one positive number"),
    ("npz_degrees", "", "joint 4 reaches -134.989, beyond 2π rad: the angles look like degrees; convert them"),
    ("npz_is_npy", "", "it looks like a .npy array"),
    ("npz_pk_garbage", "", "cannot read"),
    ("npz_strings", " --units deg", "--units applies to CSV recordings only"),
    ("ee_far", " --ee", "the first pose is out of reach"),
    ("ee_bad_quat", " --ee", "not unit quaternions"),
    ("ee_far", " --ee --ee-tolerance -1", "--ee-tolerance must be a positive number"),
    ("ee_far", " --ee --ee-columns x,y,w", "no column 'w'"),
    ("lr_state_null", "", "'observation.state' row 2 is null"),
    ("lr_state_five", "", "row 3 has 5 values, expected 7"),
    ("lr_state_str", "", "must hold lists"),
    ("lr_info_invalid", "", "corrupt JSON file"),
    ("lr_parquet_dir", "", "is not a regular parquet file (a directory)"),
)]
IMPORT_CASES = [(f"{c[0]}-{k}" if [d[0] for d in IMPORT_CASES].count(c[0]) > 1 else c[0], *c[1:])
                for k, c in enumerate(IMPORT_CASES)]
IMPORT_CASES += [("import-dev-zero-csv", "import /dev/zero --format csv --out {out}/d", "is a character device"),
                 ("import-dev-zero-npz", "import /dev/zero --format npz --out {out}/d", "not a regular file")]
IMPORT_CASES += [("import-split-flag-alone", "import {csv_text} --min-pause 0.2 --out {out}/d", "apply with --split-at-rest"),
                 ("import-ee-flag-alone", "import {csv_text} --ee-tolerance 0.1 --out {out}/d", "apply with --ee only")]
