"""Bad input through the real console script: exit 2, one short message naming the input, no traceback, nothing written.

Every case runs ``motioncomp`` in a subprocess (a small thread pool runs them side by side) on the
tiny fixtures of ``bad_input_fixtures.py``, built once. ``{name}`` in a case is a fixture's path,
``{out}`` a fresh path in the case's own folder. A case marked ``usage`` is a malformed argument
that tyro reports with its usage box; every other case must end with one ``motioncomp: error:``
line that contains the needle (any lines before it must be ``motioncomp: warning:`` lines).
"""

from __future__ import annotations

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from bad_input_fixtures import build, snapshot

# The console script next to this interpreter (a venv's bin/), else the same entry point through -c.
_SCRIPT = Path(sys.executable).with_name("motioncomp")
EXE = [str(_SCRIPT)] if _SCRIPT.is_file() else [
    sys.executable, "-c", "import sys; from motioncomp.cli.main import main; sys.argv[0] = 'motioncomp'; main()"]
NP = "--no-progress"

# (id, arguments, needle[, "usage"])
CASES = [
    # generate
    ("gen-seed-negative", "generate --primitive reach+x --n 2 --seed -1 --out {out}/x", "--seed"),
    ("gen-seed-too-big", "generate --primitive reach+x --n 2 --seed 4294967296 --out {out}/x", "--seed"),
    ("gen-out-under-file", "generate --primitive reach+x --n 2 --out {afile}/x", "is a file"),
    ("gen-q0-strings", "generate --primitive reach+x --q0 {q0_strings} --out {out}/x", "strings"),
    ("gen-q0-complex", "generate --primitive reach+x --q0 {q0_complex} --out {out}/x", "complex"),
    ("gen-q0-text", "generate --primitive reach+x --q0 {q0_text} --out {out}/x", "not a .npy"),
    ("gen-q0-npz-as-npy", "generate --primitive reach+x --q0 {q0_npz} --out {out}/x", ".npz archive"),
    ("gen-q0-textfile-set", "generate --primitive reach+x --q0 {afile} --out {out}/x", "afile.txt"),
    ("gen-q0-six", "generate --primitive reach+x --q0 {q0_six} --out {out}/x", "shape"),
    ("gen-q0-3d", "generate --primitive reach+x --q0 {q0_3d} --out {out}/x", "shape"),
    ("gen-q0-nan", "generate --primitive reach+x --q0 {q0_nan} --out {out}/x", "NaN"),
    ("gen-q0-outside", "generate --primitive reach+x --q0 {q0_outside} --out {out}/x", "joint limits"),
    ("gen-q0-missing", "generate --primitive reach+x --q0 {out}/none.npy --out {out}/x", "not found"),
    ("gen-n-huge", "generate --primitive reach+x --n 1000000000 --out {out}/x", "memory"),
    ("gen-horizon-huge", "generate --primitive reach+x --n 2 --horizon 100000000 --out {out}/x", "memory"),
    ("gen-dt-inf", "generate --primitive reach+x --n 2 --dt inf --out {out}/x", "--dt"),
    ("gen-dt-nan", "generate --primitive reach+x --n 2 --dt nan --out {out}/x", "--dt"),
    ("gen-dt-zero", "generate --primitive reach+x --n 2 --dt 0 --out {out}/x", "--dt"),
    ("gen-out-run", "generate --primitive reach+x --n 2 --out {run}", "run directory"),
    ("gen-out-dataset", "generate --primitive reach+x --n 2 --out {data}", "--overwrite"),
    ("gen-out-trajfile", "generate --primitive reach+x --n 2 --out {traj}", "--overwrite"),
    ("gen-out-suffix", "generate --primitive reach+x --n 2 --out {out}/out.txt", "suffix"),
    ("gen-out-otherdir", "generate --primitive reach+x --n 2 --out {otherdir}", "existing directory"),
    ("gen-out-file", "generate --primitive reach+x --n 2 --out {png}", "suffix"),
    ("gen-bad-spec", "generate --primitive reach+w --n 2 --out {out}/x", "reach+w"),
    ("gen-n-zero", "generate --primitive reach+x --n 0 --out {out}/x", "--n"),
    ("gen-workers-zero", "generate --primitive reach+x --n 2 --workers 0 --out {out}/x", "--workers"),
    ("gen-horizon-zero", "generate --primitive reach+x --n 2 --horizon 0 --out {out}/x", "--horizon"),
    ("gen-n-text", "generate --primitive reach+x --n abc --out {out}/x", "--n", "usage"),
    # plot
    ("plot-max-paths-zero", "plot {data} --out {out}/p.png --max-paths 0", "--max-paths"),
    ("plot-max-paths-negative", "plot {data} --out {out}/p.png --max-paths -3", "--max-paths"),
    ("plot-empty-set", "plot {empty} --out {out}/p.png", "at least one trajectory"),
    ("plot-one-state", "plot {one_state} --out {out}/p.png", "at least one trajectory"),
    ("plot-meta-list", "plot {meta_list} --out {out}/p.png", "JSON object"),
    ("plot-npz-meta-list", "plot {npz_meta_list} --out {out}/p.png", "JSON object"),
    ("plot-out-under-file", "plot {data} --out {afile}/p.png", "is a file"),
    ("plot-out-not-png", "plot {data} --out {out}/p.txt", ".png"),
    ("plot-out-existing", "plot {data} --out {png}", "--overwrite"),
    ("plot-missing", "plot {out}/nothing --out {out}/p.png", "no trajectory set"),
    ("plot-not-npz", "plot {not_npz} --out {out}/p.png", "not a valid .npz"),
    ("plot-stale-meta", "plot {stale_meta} --out {out}/p.png", "does not match"),
    ("plot-wrong-L", "plot {old_L} --out {out}/p.png", "L=32"),
    ("plot-wrong-dof", "plot {old_dof} --out {out}/p.png", "robot.dof=6"),
    ("plot-labels-short", "plot {labels3} --out {out}/p.png", "'label'"),
    ("plot-labels-str", "plot {labels_str} --out {out}/p.png", "'label'"),
    ("plot-six-joints", "plot {six_joints} --out {out}/p.png", "6 joints"),
    ("plot-nan", "plot {nan} --out {out}/p.png", "NaN"),
    ("plot-complex", "plot {complex} --out {out}/p.png", "complex"),
    ("plot-strings", "plot {strings} --out {out}/p.png", "strings"),
    ("plot-no-q", "plot {no_q} --out {out}/p.png", "'q'"),
    ("plot-bad-ee", "plot {bad_ee} --out {out}/p.png", "'ee'"),
    # evaluate
    ("eval-seed-negative", "evaluate {data} {traj} --bootstrap 5 --seed -1", "--seed"),
    ("eval-bootstrap-huge", "evaluate {data} {traj} --bootstrap 1000000000", "memory"),
    ("eval-bootstrap-negative", "evaluate {data} {traj} --bootstrap -1", "--bootstrap"),
    ("eval-json-under-file", "evaluate {data} {traj} --json {afile}/r.json", "is a file"),
    ("eval-json-existing", "evaluate {data} {traj} --json {json}", "--overwrite"),
    ("eval-json-suffix", "evaluate {data} {traj} --json {out}/r.txt", ".json"),
    ("eval-level", "evaluate {data} {traj} --level 1.5", "--level"),
    ("eval-gamma-zero", "evaluate {data} {traj} --gamma 0", "--gamma"),
    ("eval-gamma-nan", "evaluate {data} {traj} --gamma nan", "--gamma"),
    ("eval-missing", "evaluate {out}/none {traj}", "no trajectory set"),
    ("eval-six-joints", "evaluate {six_joints} {traj}", "6 joints"),
    ("eval-meta-list", "evaluate {meta_list} {traj}", "JSON object"),
    ("eval-stale", "evaluate {stale_meta} {traj}", "does not match"),
    ("eval-other-horizon", "evaluate {horizon_odd} {traj}", "shapes differ"),
    # train
    ("train-seed-negative", "train {data} --out {out}/r --preset tiny --seed -1", "--seed"),
    ("train-seed-too-big", "train {data} --out {out}/r --preset tiny --seed 4294967296", "--seed"),
    ("train-out-file", "train {data} --out {afile} --preset tiny", "afile.txt"),
    ("train-out-under-file", "train {data} --out {afile}/r --preset tiny", "is a file"),
    ("train-out-dataset", "train {data} --out {traj} --preset tiny", "trajectory file"),
    ("train-out-otherdir", "train {data} --out {otherdir} --preset tiny", "existing directory"),
    ("train-out-run", "train {data} --out {run} --preset tiny", "--resume"),
    ("train-meta-list", "train {meta_list} --out {out}/r --preset tiny", "JSON object"),
    ("train-npz-meta-list", "train {npz_meta_list} --out {out}/r --preset tiny", "JSON object"),
    ("train-outside-limits", "train {outside_limits} --out {out}/r --preset tiny", "joint limits"),
    ("train-wrong-L", "train {old_L} --out {out}/r --preset tiny", "L=32"),
    ("train-labels-short", "train {labels3} --out {out}/r --preset tiny", "'label'"),
    ("train-stale-meta", "train {stale_meta} --out {out}/r --preset tiny", "does not match"),
    ("train-six-joints", "train {six_joints} --out {out}/r --preset tiny", "6 joints"),
    ("train-one-traj", "train {one_traj} --out {out}/r --preset tiny", "at least 2"),
    ("train-horizon-patch", "train {horizon_odd} --out {out}/r --preset tiny", "patch"),
    ("train-device-mps", "train {data} --out {out}/r --preset tiny --device mps", "mps"),
    ("train-device-bogus", "train {data} --out {out}/r --preset tiny --device warp9", "warp9"),
    ("train-device-cuda", "train {data} --out {out}/r --preset tiny --device cuda", "cuda"),
    ("train-resume-past", "train {data} --out {run} --preset tiny --steps 1 --threads 1 --device cpu --resume",
     "already at step 2"),
    ("train-resume-nothing", "train {data} --out {out}/r --preset tiny --resume", "nothing to resume"),
    ("train-resume-overwrite", "train {data} --out {run} --preset tiny --resume --overwrite", "exclude"),
    ("train-steps-zero", "train {data} --out {out}/r --preset tiny --steps 0", "--steps"),
    ("train-threads-zero", "train {data} --out {out}/r --preset tiny --threads 0", "threads"),
    ("train-batch-zero", "train {data} --out {out}/r --preset tiny --batch-size 0", "batch-size"),
    ("train-lr-negative", "train {data} --out {out}/r --preset tiny --lr -1", "lr"),
    ("train-missing-data", "train {out}/none --out {out}/r --preset tiny", "no trajectory set"),
    ("train-preset-bogus", "train {data} --out {out}/r --preset huge", "--preset", "usage"),
    # sample
    ("sample-out-under-file", "sample {run} --n 2 --out {afile}/x.npz", "is a file"),
    ("sample-obs-strings", "sample {run} --n 2 --obs {q0_strings} --out {out}/x.npz", "strings"),
    ("sample-obs-complex", "sample {run} --n 2 --obs {q0_complex} --out {out}/x.npz", "complex"),
    ("sample-obs-six", "sample {run} --n 2 --obs data:{six_joints} --out {out}/x.npz", "6 joints"),
    ("sample-obs-outside", "sample {run} --n 2 --obs data:{outside_limits} --out {out}/x.npz", "joint limits"),
    ("sample-obs-bogus", "sample {run} --n 2 --obs bogus --out {out}/x.npz", "--obs"),
    ("sample-n-huge", "sample {run} --n 1000000000 --out {out}/x.npz --device cpu", "memory"),
    ("sample-patch0", "sample {run_patch0} --n 2 --out {out}/x.npz", "model.patch"),
    ("sample-T50", "sample {run_T50} --n 2 --out {out}/x.npz --device cpu", "schedule"),
    ("sample-h32", "sample {run_h32} --n 2 --out {out}/x.npz --device cpu", "horizon"),
    ("sample-model-h32", "sample {run_model_h32} --n 2 --out {out}/x.npz --device cpu", "horizon"),
    ("sample-model-list", "sample {run_list} --n 2 --out {out}/x.npz", "model"),
    ("sample-broken-weights", "sample {run_broken_weights} --n 2 --out {out}/x.npz --device cpu", "corrupt weights"),
    ("sample-device-mps", "sample {run} --n 2 --out {out}/x.npz --device mps", "mps"),
    ("sample-out-dataset", "sample {run} --n 2 --out {data}", "--overwrite"),
    ("sample-out-suffix", "sample {run} --n 2 --out {out}/out.txt", "suffix"),
    ("sample-out-otherdir", "sample {run} --n 2 --out {otherdir}", "existing directory"),
    ("sample-out-run", "sample {run} --n 2 --out {run}", "run directory"),
    ("sample-seed-negative", "sample {run} --n 2 --seed -1 --out {out}/x.npz", "--seed"),
    ("sample-n-zero", "sample {run} --n 0 --out {out}/x.npz", "--n"),
    ("sample-steps-zero", "sample {run} --n 2 --steps 0 --out {out}/x.npz", "--steps"),
    ("sample-missing-run", "sample {out}/none --n 2 --out {out}/x.npz", "no run directory"),
    ("sample-data-as-run", "sample {data} --n 2 --out {out}/x.npz", "config.json"),
    ("sample-sampler-bogus", "sample {run} --sampler bogus --out {out}/x.npz", "--sampler", "usage"),
    # compose
    ("compose-obs-strings", "compose {run} {run} --n 2 --obs {q0_strings} --out {out}/x.npz", "strings"),
    ("compose-out-under-file", "compose {run} {run} --n 2 --out {afile}/x.npz", "is a file"),
    ("compose-seed-negative", "compose {run} {run} --n 2 --seed -1 --out {out}/x.npz", "--seed"),
    ("compose-weights-text", "compose {run} {run} --n 2 --weights 1,x --out {out}/x.npz", "--weights"),
    ("compose-weights-count", "compose {run} --n 2 --weights 1,1 --out {out}/x.npz --device cpu", "weights"),
    ("compose-out-dataset", "compose {run} {run} --n 2 --out {data}", "--overwrite"),
    ("compose-n-huge", "compose {run} {run} --n 1000000000 --out {out}/x.npz --device cpu", "memory"),
    ("compose-patch0", "compose {run} {run_patch0} --n 2 --out {out}/x.npz --device cpu", "model.patch"),
    ("compose-device-mps", "compose {run} {run} --n 2 --out {out}/x.npz --device mps", "mps"),
    ("compose-levels", "compose {run} {run} --n 2 --sampler ula --ula-levels 3 --out {out}/x.npz", "LO:HI"),
    ("compose-out-suffix", "compose {run} {run} --n 2 --out {out}/out.txt", "suffix"),
    # toy2d
    ("toy-seed-negative", "toy2d --out {out}/t --analytic --seed -1", "--seed"),
    ("toy-out-file", "toy2d --out {afile} --analytic", "afile.txt"),
    ("toy-out-under-file", "toy2d --out {afile}/t --analytic", "is a file"),
    ("toy-out-dataset", "toy2d --out {data} --analytic", "dataset directory"),
    ("toy-weights", "toy2d --out {out}/t --analytic --weights 1:x", "--weights"),
    ("toy-stds", "toy2d --out {out}/t --analytic --stds 1", "stds"),
    ("toy-n-zero", "toy2d --out {out}/t --analytic --n 0", "--n"),
    # reproduce
    ("repro-out-file", "reproduce --preset smoke --out {afile}", "afile.txt"),
    ("repro-out-dataset", "reproduce --preset smoke --out {data}", "dataset directory"),
    ("repro-out-under-file", "reproduce --preset smoke --out {afile}/r", "is a file"),
    ("repro-only-bogus", "reproduce --preset smoke --out {out}/r --only table9", "table9"),
    ("repro-threads-zero", "reproduce --preset smoke --out {out}/r --threads 0", "--threads"),
    ("repro-device-mps", "reproduce --preset smoke --out {out}/r --device mps", "mps"),
    ("repro-preset-bogus", "reproduce --preset huge --out {out}/r", "--preset", "usage"),
    # bench
    ("bench-out-suffix", "bench --quick --out {out}/b.txt", ".md"),
    ("bench-out-under-file", "bench --quick --out {afile}/b.md", "is a file"),
    ("bench-json-existing", "bench --quick --out {out}/b.md --json {json}", "--overwrite"),
    ("bench-out-dir", "bench --quick --out {otherdir}", ".md"),
    ("bench-device-bogus", "bench --quick --device mps --out {out}/b.md", "--device", "usage"),
    ("unknown-command", "frobnicate", "frobnicate", "usage"),
]


@pytest.fixture(scope="module")
def fixtures(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad_input")
    f = build(root / "in")
    return root, f


def _run_case(root: Path, f: dict, case: tuple) -> tuple:
    name, args, needle = case[:3]
    out = root / "cases" / name
    out.mkdir(parents=True)
    argv = [a.format(out=out, **f) for a in args.split()]
    if argv[0] in ("generate", "train", "sample", "compose", "toy2d", "reproduce"):
        argv.append(NP)
    before = snapshot(root / "in")
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "PYTHONWARNINGS": "ignore"}
    p = subprocess.run(EXE + argv, capture_output=True, text=True, env=env, timeout=300)
    changed = snapshot(root / "in") != before or snapshot(out) != {}
    return p.returncode, p.stderr, changed


@pytest.fixture(scope="module")
def results(fixtures):
    root, f = fixtures
    workers = int(os.environ.get("MOTIONCOMP_TEST_WORKERS", "4"))
    with ThreadPoolExecutor(workers) as pool:
        done = pool.map(lambda c: _run_case(root, f, c), CASES)
        return {c[0]: r for c, r in zip(CASES, done)}


def test_there_are_enough_cases_and_every_command_is_covered():
    from motioncomp.cli.main import collect_commands

    assert len(CASES) >= 80 and len({c[0] for c in CASES}) == len(CASES)
    covered = {c[1].split()[0] for c in CASES}
    assert set(collect_commands()) <= covered


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input(results, case):
    code, err, changed = results[case[0]]
    assert code == 2, (code, err[-2000:])
    assert "Traceback" not in err, err[-2000:]
    assert not changed, "an output was created or changed"
    if len(case) > 3:  # tyro's usage box
        assert case[2] in err, err
        return
    lines = err.strip().splitlines()
    assert lines and lines[-1].startswith("motioncomp: error: "), err
    assert all(l.startswith("motioncomp: warning: ") for l in lines[:-1]), err
    assert len(lines[-1]) < 400 and case[2] in lines[-1], lines[-1]
