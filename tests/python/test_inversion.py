"""Angular-acceleration actions through the nominal inversion (hsv_env.inversion): ν = f + G u0
inverts back to u0 on random observations, bad input raises, the single-env wrapper, the
training pipeline and the loaded policy apply the same batch function."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hsv_env
from hsv_env import _core
from hsv_env.errors import InvalidInputError
from hsv_env.inversion import (
    NominalInversionAction,
    action_config,
    invert,
    nominal_model,
    nu_action,
)
from hsv_env.policies import LearnedPolicy, check_policy_config
from hsv_env.policies.pipeline import PolicyInputVecEnv

LIMIT_RAD = np.deg2rad(20.0)
NU = {"space": "nu"}


def _observations(n: int, seed: int) -> np.ndarray:
    """Observations of n drawn realistic episodes a few steps after their start."""
    venv = gym.make_vec("HSVCentroid-v0", num_envs=n, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(5):
        obs, *_ = venv.step(rng.uniform(-0.3, 0.3, (n, 3)))
    venv.close()
    return np.asarray(obs)


def test_a_reachable_acceleration_inverts_to_its_deflection():
    obs = _observations(32, 4)
    f, g = nominal_model(obs)
    assert f.shape == (32, 3) and g.shape == (32, 3, 3)
    assert np.isfinite(f).all() and np.isfinite(g).all()
    u0 = np.random.default_rng(1).uniform(-0.9, 0.9, (32, 3)) * LIMIT_RAD
    nu = f + np.einsum("nij,nj->ni", g, u0)
    a = invert(obs, nu)
    np.testing.assert_allclose(a * LIMIT_RAD, u0, rtol=0, atol=1e-10)
    # and out of reach: the surfaces saturate as the baselines clip
    far = f + np.einsum("nij,nj->ni", g, np.sign(u0) * 3.0 * LIMIT_RAD)
    np.testing.assert_array_equal(invert(obs, far), np.sign(u0))


def test_the_model_is_the_one_the_env_evaluates_at_the_true_state():
    """At ideal sensors the observation carries the true state: f and G equal the env's own
    nominal model (float32 round-off of the observation aside)."""
    env = _core.Env({"conditions": "ideal"}, 0)
    obs, _ = env.reset(seed=3)
    f_env, g_env = env.nominal_model()
    f, g = nominal_model(obs[None, :])
    np.testing.assert_allclose(g[0], g_env, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(f[0], f_env, rtol=1e-3, atol=1e-5)


def test_single_equals_batch():
    obs = _observations(8, 2)
    a = np.random.default_rng(0).uniform(-1, 1, (8, 3))
    cfg = action_config(NU)
    assert cfg is not None
    batch = nu_action(obs, a, cfg)
    rows = np.stack([nu_action(o, x, cfg) for o, x in zip(obs, a, strict=True)])
    assert np.array_equal(batch, rows)
    assert np.all(np.abs(batch) <= 1.0)


def test_bad_input_raises():
    obs = _observations(2, 0)
    with pytest.raises(InvalidInputError, match="nu"):
        invert(obs, np.array([[0.0, np.nan, 0.0], [0.0, 0.0, 0.0]]))
    with pytest.raises(InvalidInputError, match="nu"):
        invert(obs, np.zeros((3, 3)))
    with pytest.raises(InvalidInputError, match="obs"):
        invert(obs[:, :24], np.zeros((2, 3)))
    with pytest.raises(InvalidInputError, match="nu"):
        invert(obs[0], np.zeros(4))
    with pytest.raises(InvalidInputError, match="obs"):
        invert(np.array(["a"] * 25), np.zeros(3))
    with pytest.raises(InvalidInputError, match="action.nu_max"):
        action_config({"space": "nu", "nu_max": [1.0, 0.0, 1.0]})
    with pytest.raises(InvalidInputError, match="action.nu_max"):
        action_config({"nu_max": [1.0, 2.0]})
    with pytest.raises(InvalidInputError, match="action.space"):
        action_config({"space": "surfaces"})
    with pytest.raises(InvalidInputError, match="action.gain"):
        action_config({"space": "nu", "gain": 1})
    with pytest.raises(InvalidInputError, match="residual"):
        check_policy_config({"action": NU, "residual": {"base": "tsmc", "k": 0.1}})
    assert action_config(NU) == {"space": "nu", "nu_max": list(_core.NU_MAX_RAD_S2)}
    assert action_config(None) is None


def test_wrapper_sends_the_inversion_of_the_latest_observation():
    env = NominalInversionAction(gym.make("HSVCentroid-v0"))
    inner = hsv_env.HSVCentroidEnv()
    obs, _ = env.reset(seed=5)
    o2, _ = inner.reset(seed=5)
    assert np.array_equal(obs, o2)
    np.testing.assert_array_equal(env.nu_max_rad_s2, _core.NU_MAX_RAD_S2)
    rng = np.random.default_rng(3)
    for _ in range(30):
        a = rng.uniform(-1, 1, 3).astype(np.float32)
        want = nu_action(o2, a, env.cfg)
        obs, r, term, trunc, _ = env.step(a)
        o2, r2, term2, trunc2, _ = inner.step(want)
        assert np.array_equal(obs, o2) and r == r2 and term == term2 and trunc == trunc2
    with pytest.raises(RuntimeError, match="reset"):
        NominalInversionAction(gym.make("HSVCentroid-v0")).step(np.zeros(3))
    with pytest.raises(InvalidInputError, match="nu_max"):
        NominalInversionAction(gym.make("HSVCentroid-v0"), nu_max=[1.0, -1.0, 1.0])


def test_training_pipeline_and_loaded_policy_act_alike():
    """The Rust batch of training sends what the loaded policy sends at evaluation."""
    import torch
    from stable_baselines3 import PPO

    from hsv_env.sb3 import HSVVecEnv

    venv = PolicyInputVecEnv(HSVVecEnv(3, seed=1, severity="severe"), action=NU)
    torch.manual_seed(0)
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=8, seed=0, device="cpu")
    with torch.no_grad():
        model.policy.action_net.weight.normal_(0.0, 0.3)
    applied: list[np.ndarray] = []
    inner = venv.venv.step_async
    venv.venv.step_async = lambda a: (applied.append(np.array(a)), inner(a))[1]
    pol = LearnedPolicy(model, {"action": NU}).batched(3)
    x = venv.reset()
    pol.reset()
    for _ in range(40):
        raw = venv._raw.copy()
        want = pol(raw)
        act, _ = model.predict(x, deterministic=True)
        x, _, done, _ = venv.step(act)
        assert np.array_equal(applied[-1], want)
        # the sent action is the inversion, not the policy's output
        assert not np.allclose(applied[-1], np.clip(act, -1, 1))
        assert not done.any()
    with pytest.raises(ValueError, match="residual"):
        PolicyInputVecEnv(HSVVecEnv(1, seed=1), residual={"base": "tsmc", "k": 0.1}, action=NU)


def test_train_config_reads_the_action_section(tmp_path):
    from hsv_env.train.config import TrainConfig, load_config

    cfg = load_config("train/configs/experiments/ppo_nu.yaml")
    base = load_config("train/configs/ppo.yaml")
    assert cfg.action == {"space": "nu", "nu_max": list(_core.NU_MAX_RAD_S2)}
    assert base.action is None
    assert cfg.replace(action=None) == base  # the action is the only difference
    assert TrainConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ValueError, match="action.nu_max"):
        TrainConfig.from_dict({"total_timesteps": 1, "action": {"nu_max": [1, 1]}})
    with pytest.raises(ValueError, match="residual"):
        TrainConfig.from_dict(
            {"total_timesteps": 1, "action": NU, "residual": {"base": "tsmc", "k": 0.1}}
        )
