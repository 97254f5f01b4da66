"""The learned-controller pipeline: features, residual composition, train ≡ evaluation, shift blindness."""

from __future__ import annotations

import numpy as np
import pytest

import hsv_env
from hsv_env import controllers
from hsv_env.observation import OBS_DIM
from hsv_env.policies import LearnedPolicy
from hsv_env.policies.pipeline import ObsFeatures, PolicyInputVecEnv, compose

FEATS = {"fine_error": True, "integral": True, "base_action": True}
RESIDUAL = {"base": "tsmc", "k": 0.15}


def _model(venv, head_scale: float):
    import torch
    from stable_baselines3 import PPO

    torch.manual_seed(0)
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=8, seed=0, device="cpu")
    with torch.no_grad():
        model.policy.action_net.weight.normal_(0.0, head_scale)
        model.policy.action_net.bias.zero_()
    return model


def _wrapped(n: int = 2, residual=RESIDUAL, **kw):
    from hsv_env.sb3 import HSVVecEnv

    venv = HSVVecEnv(n, seed=3, severity="severe", **kw)
    return PolicyInputVecEnv(venv, FEATS, residual, {"size": 0.1, "rate": 0.5})


def test_features_resolve_fine_errors_and_integrate():
    f = ObsFeatures({"fine_error": True, "integral": True, "integral_tau": 2.0}, 1)
    obs = np.zeros((1, OBS_DIM), np.float32)
    obs[0, 9] = 0.05 / 10.0  # e_p = 0.05 deg/s in the obs's 10 deg/s units
    x = f(obs)
    assert x.shape == (1, OBS_DIM + 6)
    assert x[0, OBS_DIM] == pytest.approx(np.tanh(0.5), rel=1e-5)  # fine error at 0.1 deg/s scale
    for _ in range(99):
        x = f(obs)
    # leaky integral after 1 s of constant e: τ e (1 − (1 − Δt/τ)^100), in units of 0.1 deg/s·s
    want = 2.0 * 0.05 * (1 - (1 - 0.01 / 2.0) ** 100) / 0.1
    assert x[0, OBS_DIM + 3] == pytest.approx(want, rel=1e-4)
    f.reset()
    assert f(obs)[0, OBS_DIM + 3] == pytest.approx(0.01 * 0.05 / 0.1, rel=1e-4)
    with pytest.raises(ValueError, match="unknown keys"):
        ObsFeatures({"integrale": True}, 1)


def test_residual_with_zero_head_is_its_base_controller():
    venv = _wrapped()
    model = _model(venv, 0.0)
    pol = LearnedPolicy(model, {"features": FEATS, "residual": RESIDUAL}).batched(2)
    base = controllers.make("tsmc").batched(2)
    env = hsv_env.HSVCentroidEnv(severity="severe")
    obs, _ = env.reset(seed=2)
    pol.reset()
    for _ in range(50):
        o2 = np.repeat(obs[None, :], 2, axis=0)
        a, b = pol(o2), base(o2)
        assert np.array_equal(a, b)
        obs, *_ = env.step(a[0])


@pytest.mark.parametrize("beta", [1.0, 0.3])
def test_training_wrapper_and_loaded_policy_act_alike(beta):
    """What the agent is trained on (wrapper) is what the loaded policy does at evaluation."""
    residual = {**RESIDUAL, "filter": beta}
    venv = _wrapped(residual=residual)
    model = _model(venv, 0.3)
    applied: list[np.ndarray] = []
    inner_step = venv.venv.step_async
    venv.venv.step_async = lambda a: (applied.append(np.array(a)), inner_step(a))[1]
    pol = LearnedPolicy(model, {"features": FEATS, "residual": venv.residual}).batched(2)
    assert venv.residual["gains"] == controllers.make("tsmc").gains()  # pinned at training time
    assert venv.residual["preset"] == controllers.DEFAULT_PRESET
    x = venv.reset()
    raw = venv._raw.copy()
    pol.reset()
    for _ in range(60):
        want = pol(raw)
        act, _ = model.predict(x, deterministic=True)
        x, rew, done, infos = venv.step(act)
        assert np.array_equal(applied[-1], want)
        assert not done.any()
        raw = venv._raw.copy()
    # the residual moved the action away from the base (the head is not zero)
    assert not np.allclose(
        want, compose(controllers.make("tsmc").batched(2)(raw), np.zeros((2, 3)), RESIDUAL)
    )


def test_penalty_is_on_the_residual_only():
    a = _wrapped(1)
    b = PolicyInputVecEnv(a.venv.__class__(1, seed=3, severity="severe"), FEATS, RESIDUAL)
    a.reset(), b.reset()
    act = np.full((1, 3), 0.5, np.float32)
    _, ra, *_ = a.step(act)
    _, rb, *_ = b.step(act)
    # size 0.1·mean(0.25) + rate 0.5·mean(0.25) from π_prev = 0
    assert float(rb[0] - ra[0]) == pytest.approx(0.1 * 0.25 + 0.5 * 0.25, rel=1e-5)


def test_learned_policy_ignores_the_true_shift():
    """Like the sliding-mode controllers, a learned policy never sees entries 25-27."""
    env = hsv_env.HSVCentroidEnv(severity="severe", observe_shift=True)
    obs, _ = env.reset(seed=5, options={"shift": {"profile": "step", "onset": 0.5}})
    seq = [obs]
    tsmc = controllers.make("tsmc")
    for _ in range(150):
        obs, *_ = env.step(tsmc(obs[:OBS_DIM]))
        seq.append(obs)
    seq = np.array(seq)
    other = seq.copy()
    other[:, 25:28] = np.random.default_rng(1).uniform(-1, 1, (len(seq), 3))
    model = _model(_wrapped(), 0.3)
    with pytest.raises(hsv_env.InvalidInputError, match="frame_stack"):
        LearnedPolicy(model, {"features": FEATS, "residual": RESIDUAL, "frame_stack": 2})
    pols = [LearnedPolicy(model, {"features": FEATS, "residual": RESIDUAL}) for _ in range(3)]
    for p in pols:
        p.reset()
    for o1, o2 in zip(seq, other, strict=True):
        x, y, z = pols[0](o1), pols[1](o2), pols[2](o1[:OBS_DIM])
        assert np.array_equal(x, y) and np.array_equal(x, z)


@pytest.mark.parametrize("name", ["ppo", "ppo_residual"])
def test_packaged_policies_ignore_the_true_shift(name):
    from hsv_env.policies import PACKAGED, _files, load

    if not (_files() / f"{PACKAGED[name]}.pth").exists():
        pytest.fail(f"packaged policy {name} is missing")
    pol = load(name)
    rng = np.random.default_rng(0)
    obs = rng.uniform(-0.2, 0.2, (40, 28)).astype(np.float32)
    other = obs.copy()
    other[:, 25:28] = rng.uniform(-1, 1, (40, 3))
    a, b = pol.batched(40), pol.batched(40)
    a.reset(), b.reset()
    assert np.array_equal(a(obs), b(other))


def test_evaluate_help_states_every_default(capsys):
    from conftest import check_help as check

    from hsv_env import evaluate

    with pytest.raises(SystemExit) as e:
        evaluate.main(["--help"])
    assert e.value.code == 0
    check(capsys.readouterr().out)


# -- asymmetric actor-critic (features.privileged) ------------------------------------------------
PRIV_FEATS = {"fine_error": True, "integral": True, "privileged": True}


def _asymmetric(n: int = 3, frame_stack: int = 2):
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecFrameStack

    from hsv_env.policies.asymmetric import AsymmetricActorCriticPolicy
    from hsv_env.sb3 import HSVVecEnv

    venv = HSVVecEnv(n, seed=4, severity="severe", observe_shift=True)
    piped = PolicyInputVecEnv(venv, PRIV_FEATS)
    env = VecFrameStack(piped, frame_stack)
    mask = piped.features.actor_mask(frame_stack)
    torch.manual_seed(0)
    model = PPO(AsymmetricActorCriticPolicy, env, n_steps=8, batch_size=8, seed=0, device="cpu",
                policy_kwargs={"actor_mask": mask.tolist()})  # fmt: skip
    with torch.no_grad():  # every weight random, so any leak of the block would show
        for p in model.policy.parameters():
            p.normal_(0.0, 0.5)
    return venv, piped, env, model, mask


def test_privileged_block_is_the_true_shift_and_true_error():
    venv, piped, env, _, mask = _asymmetric(n=3, frame_stack=1)
    from hsv_env.policies.pipeline import PRIVILEGED_DIM

    obs = env.reset()
    assert obs.shape == (3, OBS_DIM + 6 + PRIVILEGED_DIM)
    assert (
        mask.shape == (obs.shape[1],)
        and mask[-PRIVILEGED_DIM:].sum() == 0
        and mask[:-PRIVILEGED_DIM].all()
    )
    for _ in range(120):  # past the drawn onsets of some sub-envs
        obs, *_ = env.step(np.zeros((3, 3), np.float32))
    raw = piped._raw
    assert np.abs(raw[:, 25:28]).max() > 0  # a shift is there to be seen
    np.testing.assert_array_equal(obs[:, -PRIVILEGED_DIM:-3], raw[:, 25:28])
    true_e = np.degrees(venv.true_rate_errors())
    np.testing.assert_allclose(obs[:, -3:], np.tanh(true_e / 0.1), rtol=1e-6, atol=1e-6)
    measured_e = raw[:, 9:12] * 10.0
    assert not np.allclose(true_e, measured_e, atol=1e-4)  # the gyros' error is not the truth


def test_asymmetric_actor_is_blind_to_the_privileged_block_and_the_critic_is_not():
    import torch

    _, _, env, model, mask = _asymmetric()
    rng = np.random.default_rng(2)
    obs = rng.normal(0.0, 1.0, (16, mask.size)).astype(np.float32)
    other = obs.copy()
    other[:, mask == 0] = rng.normal(0.0, 3.0, (16, int((mask == 0).sum())))
    a1, _ = model.predict(obs, deterministic=True)
    a2, _ = model.predict(other, deterministic=True)
    np.testing.assert_array_equal(a1, a2)
    with torch.no_grad():
        v1 = model.policy.predict_values(torch.as_tensor(obs))
        v2 = model.policy.predict_values(torch.as_tensor(other))
    assert not torch.allclose(v1, v2)
    # a changed seen entry does change the action (the test can fail)
    seen = obs.copy()
    seen[:, 0] += 1.0
    assert not np.array_equal(model.predict(seen, deterministic=True)[0], a1)


def test_asymmetric_model_round_trips_and_acts_with_zeros(tmp_path):
    from stable_baselines3 import PPO

    _, _, env, model, mask = _asymmetric()
    model.save(tmp_path / "m.zip")
    back = PPO.load(tmp_path / "m.zip", device="cpu")
    assert type(back.policy).__name__ == "AsymmetricActorCriticPolicy"
    np.testing.assert_array_equal(back.policy.pi_features_extractor.mask.numpy(), mask)
    pol = LearnedPolicy(back, {"features": PRIV_FEATS, "frame_stack": 2}).batched(2)
    o = np.random.default_rng(3).uniform(-0.2, 0.2, (2, 28)).astype(np.float32)
    pol.reset()
    act = pol(o)
    # what the evaluation pipeline feeds: features with a zero privileged block, stacked after zeros
    f = ObsFeatures(PRIV_FEATS, 2)(o)
    assert np.all(f[:, -6:] == 0)
    x = np.concatenate([np.zeros_like(f), f], axis=1)
    want, _ = back.predict(x, deterministic=True)
    np.testing.assert_allclose(act, np.clip(want, -1, 1), rtol=1e-6)
    with pytest.raises(ValueError, match="observe_shift"):
        from hsv_env.sb3 import HSVVecEnv

        PolicyInputVecEnv(HSVVecEnv(1, seed=0), PRIV_FEATS).reset()
