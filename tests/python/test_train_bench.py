"""PPO training smoke run, the bench CLI, and the shipped policies."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hsv_env import evaluation as ev

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "train" / "configs"


def _tiny_config(residual: bool = False) -> dict:
    from hsv_env.train.ppo import load_config

    cfg = load_config(CONFIGS / "archive" / "ppo_v0_baseline.yaml")
    cfg.update(total_timesteps=1024, num_envs=4, checkpoint_freq_steps=512, frame_stack=2)
    cfg["ppo"] = {**cfg["ppo"], "n_steps": 128, "batch_size": 256, "n_epochs": 1}
    cfg["eval"] = {"freq_steps": 512, "per_severity": 1}
    if residual:
        cfg["features"] = {"fine_error": True, "integral": True, "base_action": True}
        cfg["residual"] = {"base": "tsmc", "k": 0.15}
        cfg["penalty"] = {"size": 0.05, "rate": 0.5}
        cfg["policy"] = {**cfg["policy"], "zero_init_head": True}
    return cfg


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    from hsv_env.train.ppo import run

    out = tmp_path_factory.mktemp("run")
    meta = run(_tiny_config(), out_dir=out, progress_bar=False)
    return out, meta


def test_training_smoke_run(tiny_run):
    tmp_path, meta = tiny_run
    assert 1024 <= meta["timesteps"] <= 2000
    for f in ("final_model.zip", "best_model.zip", "metadata.json"):
        assert (tmp_path / f).exists(), f
    saved = json.loads((tmp_path / "metadata.json").read_text())
    assert saved["config"]["seed"] == 0
    assert set(saved["versions"]) >= {"hsv_env", "stable_baselines3", "torch", "gymnasium"}
    assert saved["env_steps_per_s"] > 0 and 0 < saved["env_time_share"] < 1
    assert len(saved["learning_curve"]) >= 3  # step 0, periodic, final
    assert saved["learning_curve"][0]["timesteps"] == 0
    assert any((tmp_path / "tb").iterdir())


def test_every_saved_model_carries_its_normalisation_and_config(tiny_run):
    from hsv_env.policies import load

    run_dir, _ = tiny_run
    ckpts = sorted((run_dir / "checkpoints").glob("*.zip"))
    assert len(ckpts) >= 2
    ep = ev.load_suite("public")["episodes"][60]
    for z in [run_dir / "final_model.zip", run_dir / "best_model.zip", *ckpts]:
        side = json.loads(z.with_name(z.stem + ".policy.json").read_text())
        assert side["policy_config"]["frame_stack"] == 2
        assert len(side["obs_norm"]["mean"]) == 2 * 25
        assert z.with_name(z.stem + "_vecnormalize.json").exists()
        assert not z.with_name(z.stem + "_vecnormalize.pkl").exists()
        assert side["model"]["obs_dim"] == 2 * 25
        pol = load(z)
        assert pol.frame_stack == 2 and pol.obs_norm is not None
        res = ev.run_episode(pol, ep, steps=30)
        assert res.steps == 30 and np.isfinite(res.metrics["rms"])
    # the normalisation is the run's VecNormalize statistics, not identity
    from hsv_env.policies import vecnorm

    vn = vecnorm.read(run_dir / "final_model_vecnormalize.json")
    assert np.allclose(load(run_dir / "final_model.zip").mean, vn["obs_rms"]["mean"])
    # a run directory loads its best model
    assert np.allclose(load(run_dir).mean, load(run_dir / "best_model.zip").mean)


def test_loading_a_model_without_its_sidecar_is_an_error(tiny_run, tmp_path):
    import shutil

    from hsv_env import InvalidInputError
    from hsv_env.policies import load

    run_dir, _ = tiny_run
    shutil.copy(run_dir / "final_model.zip", tmp_path / "bare.zip")
    with pytest.raises(InvalidInputError, match="policy.json"):
        load(tmp_path / "bare.zip")
    with pytest.raises(InvalidInputError, match="packaged name"):
        load("not_a_policy")
    with pytest.raises(FileNotFoundError):
        load(tmp_path / "missing.zip")


def test_evaluate_cli_scores_a_run_and_a_checkpoint(tiny_run, tmp_path):
    run_dir, _ = tiny_run
    ckpt = sorted((run_dir / "checkpoints").glob("*.zip"))[0]
    r = subprocess.run(
        [sys.executable, "-m", "hsv_env.evaluate", str(run_dir), str(ckpt), "--episodes", "1",
         "--out", str(tmp_path / "ev")],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert "| pooled | severe | 2 × 1 |" in r.stdout
    rows = json.loads((tmp_path / "ev" / "results.json").read_text())
    assert [row["severity"] for row in rows] == list(ev.SEVERITIES)
    assert all(row["runs"] == 2 and 0 <= row["success_rate"] <= 1 for row in rows)
    # --unseen draws episodes from the training distribution, disjoint from the shipped suite
    rows, results = ev.evaluate_policies([run_dir], unseen=1)
    public_seeds = {e["seed"] for e in ev.load_suite("public")["episodes"]}
    assert len(results[0]) == 4 and not public_seeds & {e for e in range(700_000, 704_000)}
    bad = subprocess.run([sys.executable, "-m", "hsv_env.evaluate", str(run_dir), "--env-kwargs", "[1]"],
                         capture_output=True, text=True)  # fmt: skip
    assert bad.returncode != 0 and "--env-kwargs" in bad.stderr


def test_bench_accepts_a_run_model_with_history(tiny_run, tmp_path):
    run_dir, _ = tiny_run
    full = ev.load_suite("public")
    sp = tmp_path / "one.json"
    sp.write_text(json.dumps({**full, "episodes": [full["episodes"][55]]}))
    subprocess.run(
        [sys.executable, "-m", "hsv_env.bench", "--suite", str(sp), "--controllers", "ppo", "--policy",
         str(run_dir / "best_model.zip"), "--out", str(tmp_path / "b")],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    rows = json.loads((tmp_path / "b" / "results.json").read_text())
    # the run stands beside the shipped PPO in one table, labelled with its path
    model = str(run_dir / "best_model.zip")
    severity = full["episodes"][55]["severity"]
    # the reference (TSMC) is always flown, then the asked entries, then the --policy paths
    assert [r["controller"] for r in rows if r["severity"] == severity] == ["TSMC", "PPO", model]
    assert all(r["success_rate"] in (0.0, 1.0) for r in rows)
    assert f"| {model} |" in (tmp_path / "b" / "results.md").read_text()
    entries = json.loads((tmp_path / "b" / "entries.json").read_text())
    assert entries["entries"] == {"TSMC": "entry", "PPO": "entry", model: "policy"}
    assert entries["policies"] == [model]
    assert model in (tmp_path / "b" / "episodes.csv").read_text()


def test_evaluate_refuses_to_pool_unrelated_policies(tiny_run, tmp_path):
    run_dir, _ = tiny_run
    r = subprocess.run(
        [sys.executable, "-m", "hsv_env.evaluate", str(run_dir), "ppo", "--episodes", "1",
         "--out", str(tmp_path / "e")],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 2 and "not seeds of one configuration" in r.stderr, r.stderr
    assert r.stderr.count("\n") == 1 and not (tmp_path / "e").exists()


def test_shipped_policy_loads_and_is_deterministic():
    from hsv_env.policies import load, metadata

    pol = load()
    meta = metadata()
    assert meta["algorithm"] == "PPO" and "seed" in meta["config"]
    assert meta["policy"]["policy_config"]["frame_stack"] == pol.frame_stack == 4
    obs = np.random.default_rng(0).uniform(-0.1, 0.1, (20, 25)).astype(np.float32)
    pol.reset()
    a1 = np.array([pol(o) for o in obs])
    pol.reset()
    a2 = np.array([pol(o) for o in obs])
    assert a1.shape == (20, 3) and np.array_equal(a1, a2)
    assert np.all(np.abs(a1) <= 1.0)
    batch = pol.batched(4)
    batch.reset()
    out = batch(np.repeat(obs[:1], 4, axis=0))
    assert out.shape == (4, 3) and np.allclose(out, a1[0], atol=1e-6)


def test_shipped_policy_succeeds_on_fixed_moderate_episodes():
    """The shipped ppo (no base controller) was trained under the realistic conditions: it flies
    public (realistic) moderate episodes and the same episodes under ideal conditions."""
    from hsv_env.policies import load, metadata

    assert metadata()["policy"]["policy_config"]["env_kwargs"]["conditions"] == "realistic"
    pol = load()
    for name in ("public", "ideal"):
        suite = ev.select(ev.load_suite(name), ["moderate"], per_severity=4)
        results = ev.run_suite(pol, suite, batched=False)
        assert all(r.success for r in results), [
            (name, r.id, r.termination_reason) for r in results
        ]
        assert max(r.metrics["rms"] for r in results) < 1.5  # deg/s


def test_shipped_residual_policy_flies_its_base_better_on_fixed_episodes():
    """ppo_residual (median of 3 seeds) on public moderate/severe episodes: it succeeds, and it does
    not track worse than its own base controller (TSMC+SMDO, gains as trained) on the same
    episodes."""
    from hsv_env import controllers
    from hsv_env.policies import load, metadata

    pol = load("ppo_residual")
    meta = metadata("ppo_residual")["policy"]["policy_config"]
    assert meta["residual"]["base"] == "tsmc_smdo"
    assert meta["env_kwargs"]["conditions"] == "realistic"
    suite = ev.select(ev.load_suite("public"), ["moderate", "severe"], per_severity=3)
    res = ev.run_suite(pol, suite, batched=True)
    own = pol.residual  # its base exactly as trained (preset and gains pinned)
    base = ev.run_suite(
        controllers.make(own["base"], preset=own["preset"], **own["gains"]), suite, batched=True
    )
    assert all(r.success for r in res), [(r.id, r.termination_reason) for r in res]
    mean = np.mean([r.metrics["rms_after_onset"] for r in res])
    assert mean <= 1.05 * np.mean([r.metrics["rms_after_onset"] for r in base])
    single = ev.run_episode(load("ppo_residual"), suite["episodes"][0])
    assert single.metrics["rms"] == pytest.approx(res[0].metrics["rms"], rel=1e-5)


def test_bench_cli_two_episode_suite(tmp_path):
    full = ev.load_suite("public")
    suite = {**full, "episodes": [full["episodes"][55], full["episodes"][80]]}
    sp = tmp_path / "two.json"
    sp.write_text(json.dumps(suite))
    out = tmp_path / "out"
    r = subprocess.run(
        [sys.executable, "-m", "hsv_env.bench", "--suite", str(sp), "--out", str(out)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert "| controller | success %" in r.stdout
    for f in ("results.md", "results.csv", "results.json", "episodes.csv", "rms_boxplot.png",
              "tracking.png", "timing.json"):  # fmt: skip
        assert (out / f).exists(), f
    rows = json.loads((out / "results.json").read_text())
    names = {row["controller"] for row in rows}
    from hsv_env.analysis.figures import LABELS
    from hsv_env.entries import NAMES

    assert names == {LABELS[c] for c in NAMES}
    assert {"PPO", "PPO residual", "PPO residual (small authority)", "PPO residual (faults)",
            "student (distilled oracle)", "TSMC", "TSMC+RBFNN", "TSMC+RBF (fixed)", "TSMC+SMDO", "INDI", "trim hold",
            "MPC (nominal model)", "TSMC, true model (privileged)",
            "oracle (planner, privileged)"} == names  # fmt: skip
    assert {row["severity"] for row in rows} == {e["severity"] for e in suite["episodes"]}
    assert all(0.0 <= row["success_rate"] <= 1.0 for row in rows)


def test_metrics_definitions():
    t = np.arange(1, 5) * 0.01
    err = np.radians(np.array([[1.0, 0, 0], [0, 2.0, 0], [0, 0, 2.0], [1.0, 0, 0]]))
    acts = np.array([[0.0, 0.0, 0.0], [0.5, 0, 0], [0.5, 0.5, 0], [1.0, 0, 1.0]])
    m = ev.episode_metrics(err, acts, np.zeros(3), t, onset=0.025)
    assert m["rms"] == pytest.approx(np.sqrt((1 + 4 + 4 + 1) / 4))
    assert m["rms_p"] == pytest.approx(np.sqrt(2 / 4))
    assert m["iae_q"] == pytest.approx(2.0 * 0.01)
    assert m["peak_error_after_onset_r"] == pytest.approx(2.0)
    assert m["peak_error_after_onset_q"] == pytest.approx(0.0)
    # after the onset (t = 0.03, 0.04): |e| = 2 and 1
    assert m["rms_after_onset"] == pytest.approx(np.sqrt((4 + 1) / 2))
    # no shift, or ended before the onset: over the steps flown
    assert ev.episode_metrics(err, acts, np.zeros(3), t, None)["rms_after_onset"] == pytest.approx(
        m["rms"]
    )
    late = ev.episode_metrics(err, acts, np.zeros(3), t, onset=5.0)
    assert (
        late["rms_after_onset"] == pytest.approx(m["rms"])
        and late["peak_error_after_onset_q"] == 2.0
    )
    # Σ|Δu| in degrees: 0, 10, 10, 10 + 10 + 20 → mean 15
    assert m["control_variation"] == pytest.approx((0 + 10 + 10 + 40) / 4)
    # surfaces: step 3 has δe + δa = 1 (limit), step 4 δa = 1 and δr = 1
    assert m["saturation"] == pytest.approx(2 / 4)


def test_sac_residual_smoke_run(tmp_path):
    from hsv_env.policies import load
    from hsv_env.train.ppo import load_config, run

    cfg = load_config(CONFIGS / "experiments" / "sac_residual.yaml")
    cfg.update(total_timesteps=256, num_envs=4, checkpoint_freq_steps=0)
    cfg["sac"] = {**cfg["sac"], "learning_starts": 64, "buffer_size": 1000}
    cfg["eval"] = {"freq_steps": 0, "per_severity": 1}
    meta = run(cfg, out_dir=tmp_path, progress_bar=False)
    assert meta["algorithm"] == "SAC" and meta["timesteps"] >= 256
    pol = load(tmp_path / "final_model.zip")
    assert pol.algorithm == "SAC" and pol.residual["base"] == cfg["residual"]["base"] == "tsmc_smdo"
    # the zero-initialised head: before learning the residual policy flew its base controller
    assert meta["learning_curve"][0]["timesteps"] == 0


def test_asymmetric_critic_config_trains_saves_and_evaluates(tmp_path):
    """ppo_asymmetric.yaml, shrunk: the asymmetric policy is built, saved with its actor mask,
    and the run evaluates itself with the privileged block at zero."""
    from hsv_env.policies import load
    from hsv_env.train.ppo import load_config, run

    cfg = load_config(CONFIGS / "experiments" / "ppo_asymmetric.yaml")
    assert cfg["features"]["privileged"] and cfg["env"]["observe_shift"]
    cfg.update(total_timesteps=512, num_envs=4, checkpoint_freq_steps=0)
    cfg["ppo"] = {**cfg["ppo"], "n_steps": 128, "batch_size": 256, "n_epochs": 1}
    cfg["eval"] = {"freq_steps": 0, "per_severity": 1}
    meta = run(cfg, out_dir=tmp_path, progress_bar=False)
    assert meta["timesteps"] >= 512
    pol = load(tmp_path / "final_model.zip")
    net = pol.model  # the network built from the sidecar (no SB3 model is unpickled)
    assert net.spec["policy"] == "AsymmetricActorCriticPolicy" and net.net.masked
    mask = net.state_dict()["pi_features_extractor.mask"].numpy()
    assert mask.size == pol.model.observation_space.shape[0] and mask.sum() == mask.size - 4 * 6
    res = ev.run_episode(pol, ev.load_suite("public")["episodes"][80], steps=40)
    assert res.steps == 40 and np.isfinite(res.metrics["rms"])


def _thin_air_cfg(fraction: float, n: int = 4) -> dict:
    from hsv_env.train.ppo import load_config

    cfg = load_config(CONFIGS / "experiments" / "ppo_thin_air.yaml")
    cfg.update(num_envs=n, seed=7)
    cfg["oversample"] = {"altitude": [39_000.0, 41_000.0], "fraction": fraction}
    return cfg


def _start_altitudes(venv) -> list[float]:
    return [s["scenario"]["initial"]["altitude"] for s in venv.reset_infos]


def test_oversampling_starts_the_chosen_fraction_in_the_band():
    from hsv_env.train.ppo import make_training_venv, oversample_config

    venv = make_training_venv(_thin_air_cfg(1.0))
    venv.reset()
    hs = _start_altitudes(venv)
    assert all(39_000.0 <= h <= 41_000.0 for h in hs) and len(set(hs)) == 4
    # the rest of the start is drawn as usual: Mach 11-18 of the realistic corridor at that altitude
    for info in venv.reset_infos:
        assert 11.0 - 1e-9 <= info["mach"] <= 18.0 + 1e-9
        assert info["altitude"] == info["scenario"]["initial"]["altitude"]

    # a fraction of the resets over many episodes, reproducibly
    def draws(seed: int) -> list[float]:
        v = make_training_venv({**_thin_air_cfg(0.5, n=1), "seed": seed})
        out = []
        for _ in range(200):
            v.reset()
            out.append(_start_altitudes(v)[0])
        return out

    a, b = draws(3), draws(3)
    assert a == b
    inside = np.mean([39_000.0 <= h <= 41_000.0 for h in a])
    # half forced into the band, plus the band's share (2 of 16 km) of the others
    assert 0.45 < inside < 0.65, inside
    with pytest.raises(ValueError, match="unknown key"):
        oversample_config({"altitude": [39_000.0, 41_000.0], "fraction": 0.5, "mach": 1})
    with pytest.raises(ValueError, match="fraction"):
        oversample_config({"altitude": [39_000.0, 41_000.0], "fraction": 0.0})
    with pytest.raises(ValueError, match="altitude"):
        oversample_config({"altitude": [41_000.0, 39_000.0], "fraction": 0.5})


def test_thin_air_config_trains_and_evaluates_on_the_unmodified_corridor(tmp_path):
    from hsv_env.policies import load
    from hsv_env.train.ppo import run

    cfg = _thin_air_cfg(0.3333333333)
    cfg.update(total_timesteps=512, checkpoint_freq_steps=0)
    cfg["ppo"] = {**cfg["ppo"], "n_steps": 128, "batch_size": 256, "n_epochs": 1}
    cfg["eval"] = {"freq_steps": 0, "per_severity": 1}
    meta = run(cfg, out_dir=tmp_path, progress_bar=False)
    assert meta["timesteps"] >= 512 and 0 < meta["env_time_share"] < 1
    saved = json.loads((tmp_path / "metadata.json").read_text())
    assert saved["config"]["oversample"]["fraction"] == pytest.approx(1 / 3)
    pol = load(tmp_path / "final_model.zip")
    assert "oversample" not in pol.config and "oversample" not in pol.env_kwargs
    res = ev.run_episode(pol, ev.load_suite("public")["episodes"][10], steps=40)
    assert res.steps == 40 and np.isfinite(res.metrics["rms"])


def test_shipped_residual_policy_flies_its_pinned_base_not_the_current_preset():
    """The packaged ppo_residual keeps the base gains it was trained with: its sidecar pins every
    gain of the base controller, so a retuned preset cannot reach it, and its base acts as the
    pinned controller does."""
    from hsv_env import HSVCentroidEnv, controllers
    from hsv_env.policies import load, metadata
    from hsv_env.policies.pipeline import ResidualBase

    pinned = metadata("ppo_residual")["policy"]["policy_config"]["residual"]
    pol = load("ppo_residual")
    assert pol.residual["gains"] == pinned["gains"]
    # every gain of the base is pinned: nothing is left for the preset to set
    assert set(pinned["gains"]) == set(controllers.make(pinned["base"]).gains())
    base = ResidualBase(pol.residual, 1, per_env_reset=True)
    assert base._singles[0].gains() == pinned["gains"]
    own = controllers.make(pinned["base"], **pinned["gains"])
    env = HSVCentroidEnv(severity="severe")
    obs, _ = env.reset(seed=3)
    for _ in range(40):
        a = base(obs[None, :])[0]
        assert np.array_equal(a, np.asarray(own(obs), dtype=np.float64))
        obs, *_ = env.step(a)


def test_bench_draws_the_learning_curve_of_ones_own_run(tiny_run, tmp_path, monkeypatch):
    """``bench --policy RUN`` (or a model .zip of the run) draws that run's curve, not the
    shipped policy's."""
    from hsv_env.cli import bench

    run_dir, _ = tiny_run
    drawn = []
    monkeypatch.setattr(bench, "learning_curve", lambda meta, path: drawn.append(Path(meta)))
    for target in (run_dir, run_dir / "final_model.zip"):
        assert bench.main(["--controllers", "tsmc", "ppo", "--policy", str(target), "--episodes",
                           "1", "--out", str(tmp_path / "b")]) == 0  # fmt: skip
    assert drawn == [run_dir, run_dir]


def test_training_says_where_it_saved_and_what_to_run_next(tiny_run):
    from hsv_env.cli.train import next_steps

    run_dir, meta = tiny_run
    text = next_steps(str(run_dir), meta)
    assert f"saved {run_dir}/best_model.zip" in text and f"{run_dir}/metadata.json" in text
    assert f"python -m hsv_env.evaluate {run_dir}" in text
    assert f"python -m hsv_env.bench --policy {run_dir}" in text
