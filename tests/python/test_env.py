"""HSVCentroid-v0 single env: API checkers, registration, episode end, determinism, replay,
pickling, input validation, fuzzing, observation decoding and rendering."""

from __future__ import annotations

import inspect
import pickle
import warnings
from types import MappingProxyType

import gymnasium as gym
import numpy as np
import pytest
from conftest import RECORD_KEYS, assert_same, random_actions, rollout
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import hsv_env
from hsv_env import _core
from hsv_env.config import ENV_DEFAULTS
from hsv_env.envs import HSVCentroidEnv
from hsv_env.errors import HSVError, InvalidInputError
from hsv_env.observation import OBS_BOUND, OBS_DIM, OBS_DIM_PRIVILEGED

SEVERITIES = ("nominal", "mild", "moderate", "severe")
TRIM_HOLD = {"reference": {"kind": "zero"}}


# -- API checkers ------------------------------------------------------------------------------
def test_gymnasium_check_env_without_warnings():
    env = gym.make("HSVCentroid-v0")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)  # also renders through spec.make in both render modes
    env.close()


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_gymnasium_check_env_render_modes(render_mode):
    env = gym.make("HSVCentroid-v0", render_mode=render_mode, severity="severe", obs_noise=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)
    env.close()


def test_sb3_check_env_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(gym.make("HSVCentroid-v0"))
        sb3_check_env(gym.make("HSVCentroid-v0", observe_shift=True).unwrapped)


# -- registration and construction -------------------------------------------------------------
@pytest.mark.parametrize("env_id", ["HSVCentroid-v0", "hsv_env:HSVCentroid-v0"])
def test_make(env_id):
    env = gym.make(env_id)
    assert isinstance(env.unwrapped, HSVCentroidEnv)
    assert env.spec is not None and env.spec.max_episode_steps == 1000
    assert env.spec.vector_entry_point == "hsv_env.vector:HSVCentroidVectorEnv"
    assert env.observation_space == gym.spaces.Box(-OBS_BOUND, OBS_BOUND, (OBS_DIM,), np.float32)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (OBS_DIM,)
    assert set(RECORD_KEYS) <= set(info) and "scenario" in info
    env.close()


def test_constructor_defaults_are_the_documented_ones():
    sig = inspect.signature(HSVCentroidEnv.__init__)
    assert sig.parameters["render_mode"].default is None
    assert sig.parameters["max_episode_steps"].default is None
    # No argument at all works, and passing every documented default explicitly changes nothing.
    plain, explicit = gym.make("HSVCentroid-v0"), gym.make("HSVCentroid-v0", **ENV_DEFAULTS)
    acts = random_actions(1, 60)
    o1, i1 = plain.reset(seed=4)
    o2, i2 = explicit.reset(seed=4)
    assert_same((o1, i1), (o2, i2))
    assert_same(rollout(plain, acts), rollout(explicit, acts))
    assert i1["scenario"]["severity"] == ENV_DEFAULTS["severity"] == "moderate"
    with_shift = gym.make("HSVCentroid-v0", observe_shift=True)
    assert with_shift.observation_space.shape == (OBS_DIM_PRIVILEGED,)
    assert with_shift.reset(seed=0)[0].shape == (OBS_DIM_PRIVILEGED,)


def _trim_hold_episode(env, seed=0):
    obs, info = env.reset(seed=seed, options=TRIM_HOLD)
    trim = obs[22:25].copy()
    # At reset the previous-action entries hold the trim: δa = δr = 0, δe = δ_trim / 20°.
    assert trim[0] == 0.0 and trim[2] == 0.0
    assert trim[1] == pytest.approx(info["deflection"][0] / np.radians(20.0), rel=1e-6)
    n, flags = 0, []
    while True:
        obs, reward, terminated, truncated, info = env.step(trim)
        n += 1
        flags.append((terminated, truncated))
        if terminated or truncated:
            return n, flags, info


def test_truncates_at_1000_steps_with_trim_hold():
    # ideal conditions: with the realistic aerodynamic error the held trim drifts out
    env = gym.make("HSVCentroid-v0", severity="nominal", conditions="ideal")
    n, flags, info = _trim_hold_episode(env)
    assert n == 1000
    assert flags[-1] == (False, True)
    assert not any(t or u for t, u in flags[:-1])
    assert "termination_reason" not in info
    assert info["t"] == pytest.approx(10.0)


def test_max_episode_steps_on_the_class_truncates_in_the_core():
    env = HSVCentroidEnv(max_episode_steps=7, severity="nominal")
    n, flags, _ = _trim_hold_episode(env)
    assert n == 7 and flags[-1] == (False, True)


# -- determinism, replay, pickling -------------------------------------------------------------
@pytest.mark.parametrize("severity", ["moderate", "severe"])
def test_same_seed_same_rollout_other_seed_different(severity):
    acts = random_actions(2, 400)
    runs = []
    for seed in (11, 11, 12):
        env = gym.make("HSVCentroid-v0", severity=severity, obs_noise=0.02)
        runs.append((env.reset(seed=seed), rollout(env, acts)))
    assert_same(runs[0], runs[1])
    assert runs[0][0][1]["scenario"] != runs[2][0][1]["scenario"]
    with pytest.raises(AssertionError):
        assert_same(runs[0], runs[2])


@pytest.mark.parametrize(
    ("kwargs", "options"),
    [
        ({}, None),
        ({"severity": "severe", "obs_noise": 0.05}, {"shift": {"profile": "random"}}),
        (
            {"severity": "mild", "aero_uncertainty": 0.2, "density_uncertainty": 0.1},
            {"reference": {"kind": "square"}},
        ),
        ({"severity": "moderate", "observe_shift": True}, None),
        ({"conditions": "ideal", "severity": "severe"}, {"conditions": "realistic"}),
        ({}, {"sensors": {"rate_noise": 0.1, "rate_bias": [0.05, -0.02, 0.0]}}),
    ],
)
def test_replay_from_info_scenario_is_bitwise(kwargs, options):
    acts = random_actions(3, 250)
    env = gym.make("HSVCentroid-v0", **kwargs)
    obs, info = env.reset(seed=21, options=options)
    if options and "shift" in options:
        assert info["scenario"]["shift"]["profile"] == options["shift"]["profile"]
    ref = rollout(env, acts, reset_on_done=False)
    fresh = gym.make("HSVCentroid-v0", **kwargs)
    fresh.reset(seed=999)  # another generator position must not matter
    obs2, info2 = fresh.reset(options=info["scenario"])
    assert_same((obs, info), (obs2, info2))
    assert_same(ref, rollout(fresh, acts, reset_on_done=False))


def test_replay_severe_random_shift_with_noise_differs_from_other_episode_seed():
    env = gym.make("HSVCentroid-v0", severity="severe", obs_noise=0.05)
    _, info = env.reset(seed=5, options={"shift": {"profile": "random", "onset": 1.0}})
    scen = info["scenario"]
    assert scen["shift"]["profile"] == "random" and scen["severity"] == "severe"
    acts = random_actions(4, 200)
    a = rollout(env, acts, reset_on_done=False)
    other = dict(scen, episode_seed=scen["episode_seed"] + 1)
    env2 = gym.make("HSVCentroid-v0", severity="severe", obs_noise=0.05)
    env2.reset(options=other)
    b = rollout(env2, acts, reset_on_done=False)
    # The episode seed drives the noise and the random shift: the observations must differ.
    assert not all(np.array_equal(x[1], y[1]) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("kwargs", [{"severity": "severe", "obs_noise": 0.03}, {}])
def test_pickle_round_trip_mid_episode(kwargs):
    env = gym.make("HSVCentroid-v0", **kwargs)
    env.reset(seed=8)
    first = random_actions(5, 37)
    rollout(env, first)
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    assert isinstance(clone, HSVCentroidEnv)
    acts = random_actions(6, 400)  # long enough to cross resets (rollout resets on done)
    a = rollout(env.unwrapped, acts)
    b = rollout(clone, acts)
    assert any(x[0] == "reset" for x in a)
    assert_same(a, b)
    # and the generator position survives: the next unseeded episodes are the same
    assert_same(env.unwrapped.reset(), clone.reset())


def test_pickle_before_reset():
    env = HSVCentroidEnv(severity="mild")
    clone = pickle.loads(pickle.dumps(env))
    acts = random_actions(7, 50)
    assert_same(env.reset(seed=1), clone.reset(seed=1))
    assert_same(rollout(env, acts), rollout(clone, acts))


# -- bad inputs --------------------------------------------------------------------------------
BAD_ACTIONS = [
    ("nan", np.array([np.nan, 0.0, 0.0]), "action"),
    ("inf", np.array([0.0, -np.inf, 0.0]), "action"),
    ("shape (2,)", np.zeros(2), "action"),
    ("shape (1, 3)", np.zeros((1, 3)), "action"),
    ("shape (4,)", np.zeros(4), "action"),
    ("shape ()", np.float64(0.2), "action"),
    ("strings", ["a", "b", "c"], "action"),
    ("dict", {"da": 0.0}, "action"),
]

BAD_OPTIONS = [
    ({"bogus": 1}, "bogus"),
    ({"shift": {"wobble_key": 1.0}}, "wobble_key"),
    ({"shift": 3}, "shift"),
    ({"shift": {"vector": "abc"}}, "vector"),
    ({"shift": {"vector": [0.1, 0.1]}}, "vector"),
    ({"shift": {"profile": "wobble"}}, "profile"),
    ({"shift": {"profile": "step", "vector": [2.5, 0.0, 0.0]}}, "vector"),
    ({"shift": {"profile": "step", "vector": [0.0, 0.6, 0.0]}}, "vector"),
    ({"shift": {"onset": -1.0}}, "onset"),
    ({"shift": {"ramp_time": 0.0}}, "ramp_time"),
    ({"shift": {"vector": [np.nan, 0.0, 0.0]}}, "vector"),
    # sine p: 3 / (π · 0.05) = 19.1° > 10° (bank cap)
    (
        {"reference": {"kind": "sine", "amplitude": [3.0, 0, 0], "frequency": [0.05, 0.2, 0.2]}},
        "amplitude",
    ),
    # square q: 2 / (2 · 0.1) = 10° > 3° (α cap)
    (
        {"reference": {"kind": "square", "amplitude": [0, 2.0, 0], "frequency": [0.2, 0.1, 0.2]}},
        "amplitude",
    ),
    ({"reference": {"kind": "triangle"}}, "kind"),
    ({"reference": {"phase": [0.0, np.inf, 0.0]}}, "phase"),
    ({"severity": "extreme"}, "severity"),
    ({"initial": {"altitude": "high"}}, "altitude"),
    ({"initial": {"altitude": 70_000.0}}, "altitude"),
    ({"uncertainty": {"aero": [1.0] * 5}}, "aero"),
    ({"episode_seed": -1}, "episode_seed"),
    ("not a dict", "options"),
]

BAD_KWARGS = [
    ({"bogus_kw": 1}, "bogus_kw"),
    ({"severity": "extreme"}, "severity"),
    ({"severity": 3}, "severity"),
    ({"kappa": 0.0}, "kappa"),
    ({"kappa": 1.5}, "kappa"),
    ({"substeps": 0}, "substeps"),
    ({"substeps": 2.5}, "substeps"),
    ({"obs_noise": -0.1}, "obs_noise"),
    ({"obs_noise": [0.1] * 5}, "obs_noise"),
    ({"aero_uncertainty": 0.9}, "aero_uncertainty"),
    ({"reference_frequency": (0.5, 0.1)}, "reference_frequency"),
    ({"reference_amplitude": (1.0, 1.0)}, "reference_amplitude"),
    ({"reward_weights": {"speed": 1.0}}, "speed"),
    ({"profile_weights": {"wobble": 1.0}}, "wobble"),
    ({"observe_shift": 1}, "observe_shift"),
    ({"render_mode": "ascii"}, "render_mode"),
    ({"max_episode_steps": 0}, "max_episode_steps"),
]


def _assert_invalid(excinfo, key):
    exc = excinfo.value
    assert isinstance(exc, ValueError) and isinstance(exc, HSVError)
    assert isinstance(exc, InvalidInputError)
    assert key in str(exc), f"{key!r} not in {str(exc)!r}"


def _twins(**kwargs):
    envs = [gym.make("HSVCentroid-v0", severity="severe", obs_noise=0.02, **kwargs) for _ in "ab"]
    pre = random_actions(8, 20)
    for e in envs:
        e.reset(seed=3)
        rollout(e, pre)
    return envs


def _assert_twins_agree(env, twin):
    acts = random_actions(9, 300)
    assert_same(rollout(env, acts), rollout(twin, acts))
    assert_same(env.reset(), twin.reset())


@pytest.mark.parametrize(("name", "action", "key"), BAD_ACTIONS, ids=[b[0] for b in BAD_ACTIONS])
def test_bad_action_raises_and_changes_nothing(name, action, key):
    env, twin = _twins()
    with pytest.raises(ValueError) as excinfo:
        env.step(action)
    _assert_invalid(excinfo, key)
    _assert_twins_agree(env, twin)


@pytest.mark.parametrize(("options", "key"), BAD_OPTIONS, ids=[b[1] for b in BAD_OPTIONS])
def test_bad_reset_options_raise_and_change_nothing(options, key):
    env, twin = _twins()
    with pytest.raises(ValueError) as excinfo:
        env.reset(options=options)
    _assert_invalid(excinfo, key)
    with pytest.raises(ValueError):  # also with a seed: the seed must not be applied either
        env.reset(seed=77, options=options)
    _assert_twins_agree(env, twin)


def test_reset_options_cross_the_seam_nested():
    """The core reads the nested options as given (any mapping) and returns the same form;
    a key of the other task's section is unknown there, named as ``section.key``."""
    env = HSVCentroidEnv()
    opts = {"severity": "mild", "shift": {"profile": "step", "vector": [0.1, 0.0, 0.0]}}
    _, a = env.reset(seed=4, options=opts)
    proxy = MappingProxyType({**opts, "shift": MappingProxyType(opts["shift"])})
    _, b = env.reset(seed=4, options=proxy)
    assert a["scenario"] == b["scenario"] == env.scenario
    assert a["scenario"]["shift"]["vector"] == [0.1, 0.0, 0.0]
    assert list(a["scenario"]) == [
        "severity", "shift", "reference", "initial", "uncertainty", "sensors", "fault",
        "conditions", "delay", "episode_seed",
    ]  # fmt: skip
    with pytest.raises(InvalidInputError, match=r"reference\.times: unknown key") as e:
        env.reset(options={"reference": {"times": [1.0, 2.0, 3.0]}})
    assert len(str(e.value).splitlines()) == 1


@pytest.mark.parametrize(("kwargs", "key"), BAD_KWARGS, ids=[b[1] for b in BAD_KWARGS])
def test_bad_constructor_kwargs_raise(kwargs, key):
    with pytest.raises(ValueError) as excinfo:
        HSVCentroidEnv(**kwargs)
    _assert_invalid(excinfo, key)
    if not {"render_mode", "max_episode_steps"} & set(kwargs):  # those are gym.make's own
        with pytest.raises(ValueError) as excinfo:
            gym.make("HSVCentroid-v0", **kwargs)
        _assert_invalid(excinfo, key)


def test_bad_seed_raises_and_changes_nothing():
    env, twin = _twins()
    for seed in (-1, 1.5, "0"):
        with pytest.raises(ValueError) as excinfo:
            env.reset(seed=seed)
        _assert_invalid(excinfo, "seed")
    _assert_twins_agree(env, twin)


def test_out_of_range_finite_actions_are_clipped():
    env, twin = _twins()
    big = random_actions(10, 50, scale=5.0)
    out_big = rollout(env, big, reset_on_done=False)
    out_clip = rollout(twin, np.clip(big, -1, 1), reset_on_done=False)
    assert_same(out_big, out_clip)


# -- fuzzing -----------------------------------------------------------------------------------
def test_fuzz_single_env_5000_steps():
    reasons = set(_core.TERMINATION_REASONS)
    rng = np.random.default_rng(2024)
    total, terminations = 0, 0
    for k, severity in enumerate(SEVERITIES):
        env = gym.make("HSVCentroid-v0", severity=severity, obs_noise=0.01 * k)
        space = env.observation_space
        obs, _ = env.reset(seed=k)
        assert space.contains(obs)
        for _ in range(1250):
            scale = rng.choice([0.2, 1.0, 3.0])
            obs, reward, terminated, truncated, info = env.step(
                rng.uniform(-scale, scale, 3).astype(np.float32)
            )
            total += 1
            assert obs.dtype == np.float32 and obs.shape == space.shape
            assert np.isfinite(obs).all() and space.contains(obs)
            assert isinstance(reward, float) and np.isfinite(reward)
            assert isinstance(terminated, bool) and isinstance(truncated, bool)
            assert all(np.isfinite(np.asarray(info[k2], dtype=float)).all() for k2 in RECORD_KEYS)
            if terminated:
                terminations += 1
                assert info["termination_reason"] in reasons
                assert info["reward_terms"]["termination"] == -50.0
            else:
                assert "termination_reason" not in info
            if terminated or truncated:
                obs, _ = env.reset()
                assert space.contains(obs)
    assert total == 5000 and terminations > 10


# -- observation decoding ----------------------------------------------------------------------
def test_decode_observation_matches_info_and_round_trips():
    env = gym.make("HSVCentroid-v0", severity="severe", observe_shift=True)
    obs, info = env.reset(seed=1, options={"shift": {"profile": "step", "onset": 0.0}})
    batch, infos = [obs], [info]
    for a in random_actions(11, 40):
        obs, _, terminated, _, info = env.step(a * 0.3)
        assert not terminated
        batch.append(obs)
        infos.append(info)
    f32 = float(np.finfo(np.float32).eps)
    for obs, info in zip(batch, infos, strict=True):
        # the observation is the measured state (info["measured"]); surfaces are exact
        d = hsv_env.decode_observation(obs)
        m = info["measured"]
        np.testing.assert_allclose(d["omega"], m["rate"], rtol=4 * f32, atol=1e-9)
        np.testing.assert_allclose(d["omega_ref"], info["rate_ref"], rtol=4 * f32, atol=1e-9)
        np.testing.assert_allclose(d["rate_error"], m["rate_error"], rtol=4 * f32, atol=1e-9)
        np.testing.assert_allclose(d["deflection"], info["deflection"], rtol=4 * f32, atol=1e-9)
        np.testing.assert_allclose(d["shift"], info["shift"], rtol=4 * f32, atol=1e-9)
        for k in ("alpha", "beta", "mu", "mach", "altitude"):
            assert d[k] == pytest.approx(m[k], rel=4 * f32, abs=1e-9), k
        assert isinstance(d["alpha"], float)
        re = hsv_env.encode_observation(d, privileged=True)
        assert re.dtype == np.float32
        np.testing.assert_array_equal(re, obs)
    # batches
    arr = np.stack(batch)
    db = hsv_env.decode_observation(arr)
    assert db["omega"].shape == (len(batch), 3) and db["alpha"].shape == (len(batch),)
    for i in (0, 17, len(batch) - 1):
        single = hsv_env.decode_observation(arr[i])
        for k, v in single.items():
            np.testing.assert_array_equal(db[k][i], v)
    # the non-privileged layout has no shift
    d25 = hsv_env.decode_observation(arr[0, :OBS_DIM])
    assert "shift" not in d25
    np.testing.assert_array_equal(hsv_env.encode_observation(d25), arr[0, :OBS_DIM])


@pytest.mark.parametrize(
    "bad", [np.zeros(24), np.zeros((2, 26)), np.zeros((2, 3, 25)), np.float32(1.0), np.zeros(0)]
)
def test_decode_observation_bad_shapes(bad):
    with pytest.raises(ValueError) as excinfo:
        hsv_env.decode_observation(bad)
    assert isinstance(excinfo.value, HSVError)
    assert "observation" in str(excinfo.value)


def test_encode_observation_missing_field():
    d = hsv_env.decode_observation(np.zeros(OBS_DIM, np.float32))
    del d["alpha"]
    with pytest.raises(InvalidInputError, match="alpha"):
        hsv_env.encode_observation(d)


# -- rendering ---------------------------------------------------------------------------------
def test_render_rgb_array_changes_over_the_episode():
    env = gym.make("HSVCentroid-v0", render_mode="rgb_array", severity="severe")
    env.reset(seed=2, options={"shift": {"profile": "step", "onset": 0.2}})
    first = env.render()
    assert isinstance(first, np.ndarray) and first.dtype == np.uint8
    assert first.ndim == 3 and first.shape[2] == 3 and first.shape[0] > 100
    for a in random_actions(12, 60):
        env.step(a * 0.5)
    later = env.render()
    assert later.shape == first.shape and later.dtype == np.uint8
    assert (later != first).mean() > 0.01
    assert later.std() > 10  # not blank
    for a in random_actions(13, 20):
        env.step(a * 0.5)
    assert not np.array_equal(env.render(), later)
    # a new episode starts a new history
    env.reset(seed=2, options={"shift": {"profile": "step", "onset": 0.2}})
    np.testing.assert_array_equal(env.render(), first)
    env.close()


def test_render_human_under_agg():
    import matplotlib

    assert matplotlib.get_backend().lower() == "agg"
    env = gym.make("HSVCentroid-v0", render_mode="human")
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for a in random_actions(14, 5):
            env.step(a)
        assert env.render() is None
    fig = env.unwrapped._figure
    assert fig is not None and len(fig.axes) == 3
    line = fig.axes[0].lines[0]
    assert len(line.get_xdata()) == 6  # reset + 5 steps, updated in place
    # closing the window makes the next render open a new one
    import matplotlib.pyplot as plt

    plt.close(fig)
    env.step(np.zeros(3, np.float32))
    new = env.unwrapped._figure
    assert new is not fig and plt.fignum_exists(new.number)
    assert len(new.axes[0].lines[0].get_xdata()) == 7
    env.close()
    assert not plt.fignum_exists(new.number)
    env.close()  # closing twice is fine


def test_render_history_directly():
    from hsv_env.render import render_history

    env = gym.make("HSVCentroid-v0", severity="severe")
    _, info = env.reset(seed=1)
    history = [info]
    for a in random_actions(15, 30):
        history.append(env.step(a)[4])
    img = render_history(history)
    assert img.dtype == np.uint8 and img.shape[2] == 3
    assert render_history(history[:1]).shape == img.shape
    assert render_history([]).shape == img.shape
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure()
    FigureCanvasAgg(fig)
    img2 = render_history(history, figure=fig)
    assert img2.dtype == np.uint8 and img2.shape[2] == 3 and len(fig.axes) == 3


def test_render_without_mode_warns_and_returns_none():
    env = gym.make("HSVCentroid-v0")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render"):
        assert env.unwrapped.render() is None
