"""`motioncomp compose` and `motioncomp toy2d` end to end on tiny checkpoints trained in a fixture."""

import json

import numpy as np
import pytest
import torch
from cli_helpers import run_cli

from motioncomp.diffusion.train import TrainConfig, train_policy
from motioncomp.robot.fr3 import home_qpos
from motioncomp.trajectories import TrajectorySet, load_trajectories, save_trajectories


def _dataset(path, horizon, seed):
    """Smooth synthetic joint trajectories from near home (what the generator's output looks like in shape)."""
    rng = np.random.default_rng(seed)
    n = 24
    q0 = home_qpos()[None] + 0.05 * rng.standard_normal((n, 7))
    s = np.linspace(0, 1, horizon + 1)[None, :, None]
    q = q0[:, None] + 0.3 * rng.standard_normal((n, 1, 7)) * np.sin(np.pi * s / 2)
    save_trajectories(path, TrajectorySet(q=q, meta={"robot": "fr3", "spec": f"synthetic{seed}", "dt": 0.05}))
    return path


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("compose")
    out = {}
    for name, horizon, seed in [("a", 16, 0), ("b", 16, 1), ("h24", 24, 2)]:
        data = _dataset(root / f"data_{name}", horizon, seed)
        cfg = TrainConfig(preset="tiny", steps=12, batch_size=8, seed=seed, device="cpu", ema_decay=0.5,
                          warmup=2, log_every=4, val_every=6, save_every=6)
        train_policy(data, root / f"run_{name}", cfg, progress=False)
        out[name] = root / f"run_{name}"
    out["root"] = root
    return out


def _run(argv, capsys):
    return run_cli(argv, capsys)


def test_compose_two_policies_writes_a_trajectory_set(runs, capsys, tmp_path):
    out = tmp_path / "composed.npz"
    code, cap = _run(["compose", str(runs["a"]), str(runs["b"]), "--weights", "0.75,0.25", "--n", "5",
                      "--seed", "3", "--out", str(out), "--no-progress", "--device", "cpu"], capsys)
    assert code == 0, cap.err
    ts = load_trajectories(out)
    assert ts.q.shape == (5, 17, 7) and ts.ee.shape == (5, 17, 3)
    assert np.allclose(ts.q[:, 0], home_qpos()[None])
    m = ts.meta
    assert m["kind"] == "composition" and m["mode"] == "blend" and m["sampler"] == "ddpm" and m["seed"] == 3
    assert m["weights"] == [0.75, 0.25] and m["normalised_weights"] == [0.75, 0.25] and len(m["runs"]) == 2
    assert m["spec"].startswith("blend(0.75*synthetic0")


def test_one_policy_weight_one_equals_motioncomp_sample(runs, capsys, tmp_path):
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    args = ["--n", "4", "--seed", "11", "--no-progress", "--device", "cpu"]
    assert _run(["compose", str(runs["a"]), "--weights", "1", "--out", str(a), *args], capsys)[0] == 0
    assert _run(["sample", str(runs["a"]), "--out", str(b), *args], capsys)[0] == 0
    qa, qb = load_trajectories(a).q, load_trajectories(b).q
    assert np.array_equal(qa, qb) and np.abs(qa[:, 1:] - qa[:, :1]).max() > 0


def test_ula_and_interpolate_config(runs, capsys, tmp_path):
    out = tmp_path / "ula.npz"
    code, cap = _run(["compose", str(runs["a"]), str(runs["b"]), "--mode", "product", "--sampler", "ula",
                      "--ula.mcmc-steps", "1", "--ula.levels", "0", "4", "--steps", "10", "--n", "3", "--out", str(out),
                      "--no-progress", "--device", "cpu"], capsys)
    assert code == 0, cap.err
    meta = load_trajectories(out).meta
    assert meta["ula"] == {"mcmc_steps": 1, "step_scale": 4.0, "levels": [0, 4], "max_step": None, "stable": True}
    # interpolate-config = the weighted mean of the policies sampled alone with the same seed stream
    base = tmp_path / "base.npz"
    code, cap = _run(["compose", str(runs["a"]), str(runs["b"]), "--sampler", "interpolate-config", "--weights",
                      "3,1", "--steps", "10", "--n", "3", "--out", str(base), "--no-progress", "--device", "cpu",
                      "--precision", "fp32"],  # the reference below samples in fp32, whatever auto picks here
                     capsys)
    assert code == 0, cap.err
    ts = load_trajectories(base)
    assert ts.meta["sampler"] == "interpolate-config" and ts.q.shape == (3, 17, 7)
    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.sampling.samplers import sample

    g = torch.Generator().manual_seed(0)
    q0 = ts.q[:, 0]
    obs = torch.as_tensor(q0, dtype=torch.float32)
    qs = []
    for r in (runs["a"], runs["b"]):
        p = load_policy(r)
        qs.append(p.representation.decode(sample(p, 3, obs=obs, steps=10, generator=g).double().numpy(), q0))
    assert np.allclose(ts.q, 0.75 * qs[0] + 0.25 * qs[1], atol=1e-9)



def test_smc_particles_from_the_cli(runs, capsys, tmp_path):
    out = tmp_path / "smc.npz"
    code, cap = _run(["compose", str(runs["a"]), str(runs["b"]), "--mode", "product", "--sampler", "smc",
                      "--smc.particles", "3", "--steps", "10", "--n", "2", "--out", str(out), "--no-progress",
                      "--device", "cpu"], capsys)
    assert code == 0, cap.err
    ts = load_trajectories(out)
    stats = ts.meta["sampler_stats"]
    assert ts.q.shape == (2, 17, 7) and stats["particles"] == 3
    assert stats["groups"] == 1  # both rows start at home: one group of 2 x 3 particles
    assert ts.meta["smc"]["particles"] == 3 and np.allclose(ts.q[:, 0], home_qpos()[None])

def test_uhmc_options_from_compose_and_sample_reach_the_sampler(runs, capsys, tmp_path):
    # on the 10-level grid (t = 99, 89, ..., 9) levels 0-40 hold 4 MCMC levels: 10 + 4 K L evaluations per sample
    grid = ["--steps", "10", "--n", "3", "--seed", "5", "--no-progress", "--device", "cpu", "--sampler", "uhmc",
            "--uhmc.levels", "0", "40"]
    paths = {k: tmp_path / f"{k}.npz" for k in ("compose", "sample", "default_damping")}
    opts = ["--uhmc.leapfrog", "3", "--uhmc.damping", "0.3"]
    assert _run(["compose", str(runs["a"]), "--weights", "1", "--out", str(paths["compose"]), *grid, *opts],
                capsys)[0] == 0
    assert _run(["sample", str(runs["a"]), "--out", str(paths["sample"]), *grid, *opts], capsys)[0] == 0
    assert _run(["sample", str(runs["a"]), "--out", str(paths["default_damping"]), *grid, "--uhmc.leapfrog", "3"],
                capsys)[0] == 0
    sets = {k: load_trajectories(p) for k, p in paths.items()}
    for k in ("compose", "sample"):
        assert sets[k].meta["uhmc"] == {"mcmc_steps": 2, "leapfrog": 3, "step_scale": 4.0, "damping": 0.3,
                                        "levels": [0, 40]}
        assert sets[k].meta["sampler_stats"]["evals_per_sample"] == 10 + 4 * 2 * 3  # leapfrog 3 (default 4: 42)
    assert sets["default_damping"].meta["uhmc"]["damping"] == 0.9
    assert np.array_equal(sets["compose"].q, sets["sample"].q)  # one policy with weight 1 is the policy
    assert not np.allclose(sets["sample"].q, sets["default_damping"].q)  # the damping reached the moves


@pytest.mark.parametrize("extra,match", [
    (["h24"], "horizon differs (16 vs 24)"),
    (["b", "--weights", "1,-1"], "positive sum"),
    (["b", "--weights", "1,x"], "--weights must be numbers"),
    (["b", "--weights", "1,1,1"], "got 3 weights for 2"),
    (["b", "--ula.mcmc-steps", "2"], "--ula.mcmc-steps applies to --sampler ula only, not 'ddpm'"),
    (["b", "--sampler", "uhmc", "--smc.particles", "2", "--smc.moves", "ula"],
     "--smc.particles, --smc.moves apply to --sampler smc only, not 'uhmc'"),
    (["b", "--sampler", "uhmc", "--uhmc.levels", "0", "200"], "uhmc levels must satisfy 0 <= lo <= hi <= 99"),
    (["b", "--sampler", "interpolate-config", "--mode", "product"], "needs --mode blend"),
])
def test_compose_errors_are_one_line(runs, capsys, tmp_path, extra, match):
    other = [str(runs[extra[0]])] + extra[1:]
    code, cap = _run(["compose", str(runs["a"]), *other, "--n", "2", "--out", str(tmp_path / "x.npz"),
                      "--no-progress", "--device", "cpu"], capsys)
    assert code == 2 and match in cap.err and cap.err.startswith("motioncomp: error:")
    assert len(cap.err.strip().splitlines()) == 1 and not (tmp_path / "x.npz").exists()


def test_toy2d_cli_analytic(capsys, tmp_path):
    code, cap = _run(["toy2d", "--analytic", "--n", "300", "--weights", "1:1,2:1", "--out", str(tmp_path),
                      "--no-progress"], capsys)
    assert code == 0, cap.err
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert [r["weights"] for r in stats["weightings"]] == [[1.0, 1.0], [2.0, 1.0]]
    assert stats["weightings"][1]["exact_mean"] == pytest.approx([5 / 3, 5 / 3])
    with np.load(tmp_path / "samples.npz") as z:
        assert set(z.files) == {"expert_1", "expert_2", "w_1_1", "w_2_1"} and z["w_2_1"].shape == (300, 2)
    assert (tmp_path / "toy2d.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "exact (1.67, 1.67)" in cap.out


def test_negated_product_stays_inside_the_joint_limits(runs, capsys, tmp_path):
    from motioncomp.metrics import joint_limit_violations

    for sampler in ("ddpm", "ula"):
        out = tmp_path / f"neg_{sampler}.npz"
        code, cap = _run(["compose", str(runs["a"]), str(runs["b"]), "--mode", "product", "--weights", "3,-2.5",
                          "--sampler", sampler, "--steps", "10", "--n", "16", "--out", str(out), "--no-progress",
                          "--device", "cpu"], capsys)
        assert code == 0, cap.err
        q = load_trajectories(out).q
        assert joint_limit_violations(q)["outside"] == 0 and np.isfinite(q).all()


@pytest.mark.parametrize("native, slowdown, asked, used", [(False, 5.0, None, "fp32"), (True, 0.5, None, "bf16"),
                                                           (True, 0.95, None, "fp32"), (False, 5.0, "bf16", "bf16")])
def test_compose_and_sample_run_and_record_the_precision_auto_resolves_to(runs, capsys, tmp_path, monkeypatch,
                                                                          native, slowdown, asked, used):
    from motioncomp.runtime import precision as pr

    monkeypatch.setattr(pr, "native_bf16", lambda device: native)  # the capability probe and benchmark, forced
    monkeypatch.setattr(pr, "bf16_slowdown", lambda device: slowdown)
    for cmd, run_dirs in (("compose", [str(runs["a"]), str(runs["b"])]), ("sample", [str(runs["a"])])):
        common = [cmd, *run_dirs, "--n", "3", "--no-progress", "--device", "cpu", "--threads", "1", "--backend", "torch"]
        ref, out = tmp_path / f"{cmd}_fp32.npz", tmp_path / f"{cmd}.npz"
        assert _run([*common, "--out", str(ref), "--precision", "fp32"], capsys)[0] == 0
        code, cap = _run([*common, "--out", str(out), *([] if asked is None else ["--precision", asked])], capsys)
        assert code == 0, cap.err
        ts = load_trajectories(out)
        assert ts.meta["precision"] == used and load_trajectories(ref).meta["precision"] == "fp32"
        assert np.array_equal(ts.q, load_trajectories(ref).q) == (used == "fp32")  # bf16 networks round differently
        assert ("without native bf16" in cap.err) == (asked == "bf16" and not native)
