"""Fuzz the import readers: random bytes, random delimited text and mutated recordings, as CSV and as .npz, give a
trajectory set or a one-line MotioncompError, never another exception."""

import gzip
import io
import zipfile

import numpy as np
import pytest

from motioncomp.export.demos import demonstrations
from motioncomp.export.import_steps import ImportOptions
from motioncomp.export.segment import SplitOptions
from motioncomp.runtime.errors import MotioncompError

GOOD = ("time;joint_1;joint_2;joint_3;joint_4;joint_5;joint_6;joint_7;x\n" +
        "".join(f"{0.1 * k:.2f};0;{-0.7 + 0.01 * k:.3f};0;-2.3;0;1.6;0.8;0.5\n" for k in range(12)))
ALPHABET = list("0123456789.,;\t -+eE#naif\n\"x_") + ["nan", "inf", "joint_", "time", "\ufeff", "é"]


def _mutations(rng):
    for _ in range(60):
        yield "bytes.csv", rng.bytes(int(rng.integers(0, 300)))
    for _ in range(60):
        yield "text.csv", "".join(rng.choice(ALPHABET, int(rng.integers(1, 200)))).encode()
    for _ in range(80):
        chars = list(GOOD)
        for _ in range(int(rng.integers(1, 6))):
            chars[int(rng.integers(len(chars)))] = str(rng.choice(ALPHABET))
        yield "mutated.csv", "".join(chars).encode()
    for _ in range(20):
        data = gzip.compress(GOOD.encode())
        yield "cut.csv.gz", data[:int(rng.integers(0, len(data)))]
    for _ in range(30):
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as z:
            z.writestr(str(rng.choice(["q.npy", "t.npy", "dt.npy", "meta.npy"])), rng.bytes(int(rng.integers(0, 200))))
        yield "zip.npz", buf.getvalue()
    for _ in range(20):
        buf = io.BytesIO()
        q = rng.normal(size=tuple(int(d) for d in rng.integers(0, 9, int(rng.integers(1, 4)))))
        np.savez(buf, q=q, t=rng.normal(size=int(rng.integers(0, 9))))
        yield "arrays.npz", buf.getvalue()


@pytest.mark.parametrize("split", [False, True])
def test_random_and_mutated_recordings_give_a_set_or_a_one_line_error(tmp_path, split):
    rng = np.random.default_rng(7 + split)
    opts = ImportOptions(horizon=8, split=SplitOptions() if split else None, trim=split)
    outcomes = {"ok": 0, "error": 0}
    for k, (name, data) in enumerate(_mutations(rng)):
        path = tmp_path / f"{k}_{name}"
        path.write_bytes(data)
        try:
            ts = demonstrations(path, opts)
            assert ts.q.shape[1:] == (9, 7) and np.isfinite(ts.q).all()
            outcomes["ok"] += 1
        except MotioncompError as e:
            assert "\n" not in str(e) and len(str(e)) < 400, (name, data[:80], str(e))
            outcomes["error"] += 1
    assert outcomes["ok"] >= 1 and outcomes["error"] > 200  # a few mutations of the good file still import
