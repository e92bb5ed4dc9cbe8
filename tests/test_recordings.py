"""``motioncomp import`` of recordings as loggers write them: delimiters, comments, BOM, column names, units, time
units, one recording per file or per directory entry, our own stream CSV and sample files, and the limits said
precisely (--trim, --margin, --robot panda)."""

import numpy as np
import pytest

from cli_helpers import run_cli
from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.limits import fr3_limits
from motioncomp.trajectories import load_trajectories

A = home_qpos()
B = np.array([0.2, -0.1, 0.15, 0.1, -0.2, 0.1, 0.3])  # rad/s


def line(t, q, sep, extra=()):
    return sep.join([repr(float(t))] + [repr(float(v)) for v in q] + [str(x) for x in extra])


def imported(capsys, src, out, *flags):
    code, cap = run_cli(["import", str(src), "--out", str(out), *map(str, flags)], capsys)
    assert code == 0, cap.err
    return load_trajectories(out), cap.out


def test_semicolons_comments_bom_blank_lines_and_no_episode_column(tmp_path, capsys):
    t = np.linspace(0, 1.2, 13)
    q = A + np.outer(t, B)
    names = ";".join(["time"] + [f"joint_{j}" for j in range(1, 8)] + ["x", "y", "z"])
    rows = [line(ti, qi, ";", (0.5, 0.0, 0.3)) for ti, qi in zip(t, q)]
    text = "\ufeff# logged by a ROS node\n# units: rad\n" + names + "\n\n" + "\n".join(rows[:6]) + "\n\n" + \
        "\n".join(rows[6:]) + "\n"
    (tmp_path / "rec.csv").write_text(text, encoding="utf-8")
    ts, out = imported(capsys, tmp_path / "rec.csv", tmp_path / "d")
    assert ts.q.shape == (1, 13, 7) and np.abs(ts.q[0] - q).max() == 0  # 13 evenly timed frames: kept as they are
    info = ts.meta["import"]
    assert info["delimiter"] == "semicolon" and info["episode_column"] is None and info["time_unit"] == "s"
    assert info["joint_columns"] == [f"joint_{j}" for j in range(1, 8)] and "wrote 1 of 1 episodes" in out
    assert ts.meta["dt"] == pytest.approx(0.1)


@pytest.mark.parametrize("sep, names, unit, scale", [
    ("\t", [f"q{j}" for j in range(1, 8)], "ms", 1e3),
    (" ", [f"panda_joint{j}" for j in range(1, 8)], "ns", 1e9),
    (",", [f"position_{j}" for j in range(7)], "s", 1.0),
])
def test_joint_name_families_and_time_units_from_the_spacing(tmp_path, capsys, sep, names, unit, scale):
    t = np.linspace(0, 0.9, 10)
    q = A + np.outer(t, B)
    stamp = 1.7e9 * scale if unit == "ns" else 0.0  # epoch nanoseconds: times are taken from the first frame
    body = [sep.join([f"{stamp + ti * scale:.0f}" if unit == "ns" else repr(float(ti * scale))] + [repr(float(v)) for v in qi])
            for ti, qi in zip(t, q)]
    header = sep.join(["stamp", *reversed(names)]) if sep == "," else sep.join(["stamp", *names])
    if sep == ",":  # position_6 first: the joints are put in order by their number
        body = [sep.join([r.split(",")[0], *reversed(r.split(",")[1:])]) for r in body]
    (tmp_path / "rec.txt").write_text(header + "\n" + "\n".join(body) + "\n")
    ts, out = imported(capsys, tmp_path / "rec.txt", tmp_path / "d", "--horizon", 9)
    assert ts.meta["import"]["time_unit"] == unit and ts.meta["dt"] == pytest.approx(0.1, rel=1e-9)
    assert np.abs(ts.q[0] - q).max() < 1e-9


def test_degrees_lists_patterns_and_the_2pi_check(tmp_path, capsys):
    t = np.linspace(0, 1, 6)
    q = A + np.outer(t, B)
    deg = np.rad2deg(q[:, ::-1])  # columns in the file: a7 .. a1, in degrees
    body = [line(ti, qi, ",") for ti, qi in zip(t, deg)]
    (tmp_path / "deg.csv").write_text("zeit," + ",".join(f"a{j}" for j in range(7, 0, -1)) + "\n" + "\n".join(body))
    order = ",".join(f"a{j}" for j in range(1, 8))
    code, cap = run_cli(["import", str(tmp_path / "deg.csv"), "--out", str(tmp_path / "x"), "--time-column", "zeit",
                         "--joint-columns", order], capsys)
    assert code == 2 and "beyond 2π rad" in cap.err and "--units deg" in cap.err and not (tmp_path / "x").exists()
    ts, _ = imported(capsys, tmp_path / "deg.csv", tmp_path / "d", "--time-column", "zeit", "--joint-columns", order,
                     "--units", "deg")
    assert np.abs(ts.q[0] - q).max() < 1e-12
    ts, _ = imported(capsys, tmp_path / "deg.csv", tmp_path / "p", "--time-column", "zeit", "--joint-columns",
                     "a[1-7]", "--units", "deg")  # a pattern: ordered by the number in the name
    assert np.abs(ts.q[0] - q).max() < 1e-12 and ts.meta["import"]["joint_columns"] == order.split(",")


def test_a_directory_of_csv_files_is_one_episode_per_file(tmp_path, capsys):
    (tmp_path / "recs").mkdir()
    t = np.linspace(0, 1, 9)
    for k in range(3):
        q = A + np.outer(t, B * (k + 1) / 3)
        (tmp_path / "recs" / f"take_{k}.csv").write_text(
            "t," + ",".join(f"joint{j}" for j in range(1, 8)) + "\n" + "\n".join(line(ti, qi, ",") for ti, qi in zip(t, q)))
    (tmp_path / "recs" / "notes.md").write_text("three takes\n")
    ts, out = imported(capsys, tmp_path / "recs", tmp_path / "d")
    assert len(ts) == 3 and ts.meta["import"]["files"] == ["take_0.csv", "take_1.csv", "take_2.csv"]
    assert np.abs(ts.q[2, -1] - (A + B)).max() < 1e-12


def test_our_own_stream_csv_and_sample_files_import(tmp_path, capsys):
    from motioncomp.data.generate import generate_demonstrations
    from motioncomp.trajectories import save_trajectories

    ts = generate_demonstrations("reach+x", 2, seed=0, horizon=8, dt=0.1, progress=False)
    save_trajectories(tmp_path / "set.npz", ts)
    back, _ = imported(capsys, tmp_path / "set.npz", tmp_path / "n")
    assert back.meta["dt"] == pytest.approx(0.1) and np.abs(back.q - ts.q).max() == 0  # the file's recorded dt
    assert run_cli(["export", str(tmp_path / "set.npz"), "--format", "csv", "--out", str(tmp_path / "s.csv"),
                    "--speed", "0.5"],
                   capsys)[0] == 0
    back, _ = imported(capsys, tmp_path / "s.csv", tmp_path / "c", "--horizon", 8, "--resample", "arc")
    info = back.meta["import"]
    assert info["episode_column"] == "trajectory" and info["joint_columns"] == [f"q{j}" for j in range(1, 8)]
    assert len(back) == 2 and np.abs(back.q[:, [0, -1]] - ts.q[:, [0, -1]]).max() < 1e-12  # rest to rest


def test_limits_said_precisely_trim_margin_and_the_panda(tmp_path, capsys):
    lim = fr3_limits()
    t = np.linspace(0, 1, 11)
    q = A + np.outer(t, B)
    q[:2] = 0.0  # two frames at the Panda's all-zero pose: joint 4 = 0 is above the FR3's -0.1518
    src = tmp_path / "zero.csv"
    src.write_text("t," + ",".join(f"joint_{j}" for j in range(1, 8)) + "\n" +
                   "\n".join(line(ti, qi, ",") for ti, qi in zip(t, q)))
    code, cap = run_cli(["import", str(src), "--out", str(tmp_path / "x")], capsys)
    assert code == 2 and f"joint 4 = 0.0000 rad at t = 0.000 s is above the FR3's {lim.upper[3]:.4f}" in cap.err
    assert "2 of 11 frames outside" in cap.err and "--trim" in cap.err and not (tmp_path / "x").exists()
    ts, out = imported(capsys, src, tmp_path / "d", "--trim", "--robot", "panda", "--horizon", 8)
    assert "trimmed episode 0: 2 leading and 0 trailing frames" in out
    assert "joint 4: Panda [-3.0718, -0.0698], FR3 [-3.0421, -0.1518]" in out
    assert "0 frames lie inside the Panda's range but outside the FR3's; 2 outside even the Panda's" in out  # joint 4
    assert np.abs(ts.q[0, 0] - q[2]).max() == 0 and ts.meta["import"]["trimmed_frames"] == 2
    near = A.copy()
    near[0] = lim.upper[0] - 0.01
    np.savez(tmp_path / "near.npz", q=np.stack([np.tile(near, (5, 1)), np.tile(A, (5, 1))]), t=t[:5])
    code, cap = run_cli(["import", str(tmp_path / "near.npz"), "--out", str(tmp_path / "m"), "--margin", "0.05"], capsys)
    assert code == 0 and "rejected episode 0: joint 1 = 2.7337 rad at t = 0.000 s is above the FR3's 2.6937 " \
        "(limit less the 0.05 rad margin)" in cap.out
    assert len(load_trajectories(tmp_path / "m")) == 1
