"""``import --split-at-rest``: a continuous recording cut into its motions at pauses (analytic), and the real
Panda recording of tests/fixtures/panda_pick_place imported in one command, split, trained on and sampled from."""

from pathlib import Path

import numpy as np

from cli_helpers import run_cli
from motioncomp.export.segment import SplitOptions, pauses, split_at_rest
from motioncomp.robot.fr3 import home_qpos
from motioncomp.trajectories import load_trajectories

FIXTURE = Path(__file__).parent / "fixtures" / "panda_pick_place" / "trajectories.csv.gz"
A = home_qpos()
B = np.array([0.2, -0.1, 0.15, 0.1, -0.2, 0.1, 0.3])


def recording(pieces, rate=50.0):
    """Concatenated (duration s, joint displacement) pieces at ``rate`` Hz: a zero displacement is a pause."""
    t, q, now, at = [0.0], [A.copy()], 0.0, A.copy()
    for duration, move in pieces:
        k = int(round(duration * rate))
        for i in range(1, k + 1):
            s = 0.5 - 0.5 * np.cos(np.pi * i / k)  # smooth from rest to rest
            t.append(now + i / rate)
            q.append(at + s * np.asarray(move))
        now, at = now + k / rate, at + np.asarray(move)
    return np.array(t), np.array(q)


def test_motions_between_pauses_are_kept_short_and_tiny_ones_dropped():
    t, q = recording([(0.4, 0 * B), (1.0, B), (0.3, 0 * B), (0.2, B), (0.3, 0 * B), (1.0, 0.3 * B), (0.3, 0 * B),
                      (1.2, -B), (0.5, 0 * B)])
    segs = split_at_rest(0, t, q, SplitOptions(min_travel=0.1))
    kept = np.array([(s.t0, s.t1) for s in segs if s.dropped is None])
    # the moves of B and -B: a smooth start and stop stay below 0.05 rad/s for two 20 ms frames at each end
    assert kept.shape == (2, 2) and np.abs(kept - [(0.44, 1.36), (3.54, 4.66)]).max() < 1e-9
    assert [s.dropped for s in segs if s.dropped] == ["shorter than 0.5 s", "moves only 0.084 rad"]
    found = np.array([(t[a], t[b]) for a, b in pauses(t, q, SplitOptions())])
    assert len(found) == 5 and np.abs(found[1] - (1.36, 1.7)).max() < 1e-9  # the 0.3 s pause and the slow end before it


def test_an_all_rest_recording_and_bad_thresholds_are_one_line_errors(tmp_path, capsys):
    t = np.linspace(0, 2, 21)
    np.savez(tmp_path / "still.npz", q=np.tile(A, (21, 1)), t=t)
    code, cap = run_cli(["import", str(tmp_path / "still.npz"), "--out", str(tmp_path / "x"), "--split-at-rest"], capsys)
    assert code == 2 and "episode 0 is at rest throughout (2.000 s" in cap.err and not (tmp_path / "x").exists()
    code, cap = run_cli(["import", str(tmp_path / "still.npz"), "--out", str(tmp_path / "x"), "--split-at-rest",
                         "--min-pause", "nan"], capsys)
    assert code == 2 and "--min-pause must be a positive number" in cap.err


def test_the_real_panda_recording_imports_in_one_command_splits_trains_and_samples(tmp_path, capsys):
    data = tmp_path / "panda"
    code, cap = run_cli(["import", str(FIXTURE), "--out", str(data), "--split-at-rest", "--trim", "--robot", "panda",
                         "--horizon", "16"], capsys)
    assert code == 0, cap.err
    info = load_trajectories(data).meta["import"]
    assert info["delimiter"] == "semicolon" and info["episode_column"] is None and info["episodes"] == 1
    assert info["segments"] == 17 and info["dropped_segments"] == 1 and info["rejected_outside_joint_limits"] == 3
    assert len(info["kept"]) == 13 and info["trimmed_frames"] == 1  # the all-zero first frame
    assert "rejected episode 0 0.00-2.53 s: joint 4 = -3.0711 rad at t = 1.482 s is below the FR3's -3.0421" in cap.out
    assert "wrote 13 of 17 motions from 1 recording (L=16" in cap.out
    run = tmp_path / "run"
    assert run_cli(["train", str(data), "--out", str(run), "--preset", "tiny", "--steps", "4", "--batch-size", "4",
                    "--threads", "1", "--device", "cpu", "--no-progress"], capsys)[0] == 0
    out = tmp_path / "s.npz"
    code, cap = run_cli(["sample", str(run), "--n", "3", "--sampler", "ddim", "--steps", "2", "--out", str(out),
                         "--device", "cpu", "--no-progress"], capsys)
    assert code == 0, cap.err
    assert load_trajectories(out).q.shape == (3, 17, 7)
