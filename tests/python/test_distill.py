"""Distillation of the oracle (DAgger, ``hsv_env.train.distill``): labels, schedule, the loop."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hsv_env.train import distill
from hsv_env.train.config import TrainConfig

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "train" / "configs"


def _config(**over) -> dict:
    from hsv_env.train.ppo import load_config

    cfg = load_config(CONFIGS / "archive" / "ppo_v0_baseline.yaml")
    cfg.update(algorithm="dagger", total_timesteps=160, num_envs=2, frame_stack=2,
               checkpoint_freq_steps=0)  # fmt: skip
    cfg["features"] = {"fine_error": True, "integral": True, "base_action": False}
    cfg["eval"] = {"freq_steps": 0, "per_severity": 1}
    cfg["ppo"] = {**cfg["ppo"], "n_steps": 32, "batch_size": 64}
    cfg["distill"] = {"iterations": 2, "epochs": 2, "batch_size": 64}
    cfg.update(over)
    return cfg


def test_beta_schedule_starts_with_cloning_and_decays():
    assert distill.beta_schedule(4, 0.5) == [1.0, 0.5, 0.25, 0.125]
    assert distill.beta_schedule(3, 0.0) == [1.0, 0.0, 0.0]


def test_teacher_label_is_the_action_in_the_policys_space():
    a = np.array([[0.5, -0.2, 1.0]])
    assert np.array_equal(distill.teacher_label(a, None, None), a)
    base = np.array([[0.1, -0.1, 0.2]])
    got = distill.teacher_label(a, base, {"k": 0.5})
    assert np.allclose(got, [[0.8, -0.2, 1.0]])  # (a − base)/k, clipped to [−1, 1]
    assert np.allclose(np.clip(base + 0.5 * got, -1, 1)[0, :2], a[0, :2])
    with pytest.raises(ValueError, match="base"):
        distill.teacher_label(a, None, {"k": 0.5})


@pytest.mark.parametrize(
    "over, match",
    [
        ({"distill": {"beta_decay": 1.5}}, "beta_decay"),
        ({"distill": {"iterations": 0}}, "iterations"),
        ({"distill": {"teacher": {"no_such_setting": 1}}}, "teacher"),
        ({"distill": {"learning_rate": 0}}, "learning_rate"),
        ({"distill": {"unknown": 1}}, "unknown"),
        ({"algorithm": "ppo"}, "only with algorithm: dagger"),
    ],
)
def test_a_bad_distill_section_names_its_key(over, match):
    cfg = _config()
    if "distill" in over:
        cfg["distill"] = {**cfg["distill"], **over.pop("distill")}
    cfg.update(over)
    with pytest.raises(ValueError, match=match):
        TrainConfig.from_dict(cfg)


def test_a_low_passed_residual_is_refused():
    cfg = TrainConfig.from_dict(
        _config(
            residual={"base": "tsmc_smdo", "k": 1.0, "filter": 0.3},
            features={"fine_error": True, "base_action": True},
        )  # fmt: skip
    )
    with pytest.raises(ValueError, match="filter"):
        distill.check(cfg)


def test_dataset_grows_and_keeps_what_it_holds():
    d = distill.Dataset(2, 3)
    d.add(np.ones((2, 2)), np.zeros((2, 3)))
    d.add(2 * np.ones((4, 2)), np.ones((4, 3)))
    assert d.n == 6 and d.x.shape[0] >= 6
    assert np.array_equal(d.x[:2], np.ones((2, 2))) and np.array_equal(
        d.x[2:6], 2 * np.ones((4, 2))
    )


def test_fit_learns_a_linear_map():
    import torch
    from stable_baselines3 import PPO

    from hsv_env.sb3 import HSVVecEnv

    torch.manual_seed(0)
    env = HSVVecEnv(1, seed=0)
    model = PPO("MlpPolicy", env, seed=0, device="cpu", n_steps=8, batch_size=8)
    rng = np.random.default_rng(0)
    x = rng.standard_normal((512, env.observation_space.shape[0])).astype(np.float32)
    y = np.tanh(x[:, :3] * 0.5).astype(np.float32)
    first = distill.fit(model, x, y, 1, 64, 1e-3, np.random.default_rng(1))
    last = distill.fit(model, x, y, 30, 64, 1e-3, np.random.default_rng(1))
    assert last < 0.2 * first


@pytest.mark.parametrize("residual", [False, True])
def test_with_beta_one_the_teacher_flies_and_labels_its_own_episode(residual):
    """β = 1: the applied action is the teacher's, so the collected episode is the oracle's own
    flight of the same seed, and the labels are its actions (base-free), or recompose them
    through the base (a residual of full authority)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecFrameStack

    from hsv_env.controllers import Oracle
    from hsv_env.policies.pipeline import PolicyInputVecEnv
    from hsv_env.sb3 import HSVVecEnv

    feats = {"fine_error": True, "base_action": residual}
    res = {"base": "tsmc_smdo", "k": 1.0, "filter": 1.0} if residual else None
    venv = HSVVecEnv(2, seed=5)
    piped = PolicyInputVecEnv(venv, feats, res)
    env = VecFrameStack(piped, 2)
    # SB3 seeds the VecEnv with the model's seed, as in training
    model = PPO("MlpPolicy", env, seed=5, device="cpu", n_steps=8, batch_size=8)
    col = distill.Collector(env, piped, venv, {}, seed=0)
    data = distill.Dataset(env.observation_space.shape[0], 30)
    col.collect(model, 15, 1.0, data)
    assert col.labels == 30 and data.n == 30 and col.teacher_cpu_s > 0
    # the oracle alone on the same seeds
    ref = HSVVecEnv(2, seed=5)
    ref.reset()
    oracle = Oracle(ref._core)
    want = []
    for _ in range(15):
        a = np.asarray(oracle(None))
        want.append(a)
        obs, *_ = ref.step(a.astype(np.float32))
    if not residual:
        assert np.allclose(data.y[:30], np.concatenate(want), atol=1e-6)
    # the same flight: a residual of full authority recomposes the teacher's action
    assert np.allclose(piped._raw, obs, atol=1e-4)
    assert not np.allclose(data.y[:30], 0.0)


def test_a_tiny_distillation_run_saves_a_loadable_student(tmp_path):
    from hsv_env.policies import load
    from hsv_env.train.ppo import run

    meta = run(_config(), out_dir=tmp_path, progress_bar=False)
    d = meta["distillation"]
    assert d["teacher"]["labels"] == 160 and d["teacher"]["cpu_s"] > 0
    assert [it["beta"] for it in d["iterations"]] == [1.0, 0.5]
    assert [it["labels"] for it in d["iterations"]] == [80, 160]
    assert meta["algorithm"] == "DAGGER" and meta["timesteps"] == 160
    side = json.loads((tmp_path / "best_model.policy.json").read_text())
    assert side["algorithm"] == "PPO"  # the acting network is PPO's actor
    policy = load(tmp_path / "best_model.zip")
    from hsv_env.envs import HSVCentroidEnv

    obs, _ = HSVCentroidEnv().reset(seed=1)
    a = policy(obs)
    assert a.shape == (3,) and np.all(np.abs(a) <= 1)
