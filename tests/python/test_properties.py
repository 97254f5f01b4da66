"""Property-based tests of the Rust–Python seam, with hypothesis.

Over every public entry point (constructor keywords, reset options, actions, ``Simulator``,
controllers, ``batched``, ``set_attr``), any input either raises ``HSVError``/``ValueError`` and
leaves the state bit for bit unchanged (compared through the core's exact pickles), or is
accepted and then gives finite observations and rewards within the documented bounds (or a
documented termination), and no step takes longer than a generous bound (a hang guard, not a
speed test). The profile is fixed (``derandomize=True``) so that CI is deterministic.
"""

from __future__ import annotations

import math
import os
import pickle
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hsv_env import _core, controllers
from hsv_env.config import ENV_DEFAULTS
from hsv_env.envs import HSVCentroidEnv
from hsv_env.errors import HSVError
from hsv_env.options import RESET_OPTIONS
from hsv_env.simulator import Simulator

settings.register_profile(
    "seam",
    derandomize=os.environ.get("HSV_HYPOTHESIS_RANDOM") != "1",
    deadline=None,
    max_examples=int(os.environ.get("HSV_HYPOTHESIS_EXAMPLES", "100")),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.load_profile("seam")

STEP_TIME_BOUND_S = 1.0
BOUND = float(_core.OBS_BOUND)
REASONS = set(_core.TERMINATION_REASONS)

# -- values: plausible ones and hostile ones ----------------------------------------------------
hostile_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-310, 1e308, -1e308, 2**64, 2**32 + 2, 0.5, 1.0, 2.0]),
    st.text(max_size=5),
    st.complex_numbers(max_magnitude=10),
)
scalars = st.one_of(hostile_scalars, st.floats(-2, 2), st.floats(0, 0.5), st.integers(0, 5))
vectors = st.one_of(
    st.lists(scalars, max_size=7),
    st.lists(st.floats(-1, 1), min_size=2, max_size=3),
    st.lists(st.floats(0.01, 3), min_size=3, max_size=3),
    st.lists(st.floats(0.5, 1.5), min_size=6, max_size=6),
    st.just(np.zeros((5, 5))),
    st.just(np.ones(3, dtype=bool)),
)
values = st.one_of(
    scalars,
    vectors,
    st.sampled_from(list(_core.SEVERITIES) + list(_core.SHIFT_PROFILES) + ["x"]),
    st.dictionaries(
        st.sampled_from(["tracking", "effort", "step", "sine", "x"]), scalars, max_size=3
    ),
)


def _assert_accepted_output(obs, reward, terminated, info, lo=-1e4):
    assert np.isfinite(obs).all() and np.abs(obs).max() <= BOUND
    assert math.isfinite(reward) and lo <= reward <= 1.0
    if terminated:
        assert info["termination_reason"] in REASONS


def _fly(env, actions, lo=-1e4):
    for a in actions:
        t0 = time.perf_counter()
        obs, r, term, trunc, info = env.step(a)
        assert time.perf_counter() - t0 < STEP_TIME_BOUND_S
        _assert_accepted_output(obs, r, term, info, lo)
        if term or trunc:
            break


def _state(env) -> bytes:
    return pickle.dumps(env._core)


actions = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=3, max_size=3),
    st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    st.lists(st.floats(-1, 1), min_size=0, max_size=5),
    hostile_scalars,
    st.sampled_from(
        [np.ones(3, dtype=bool), np.array(["a", "b", "c"]), np.ones(3, dtype=complex), np.ones((3, 1)),
         np.ones(3, dtype=np.float32), np.arange(3), None]
    ),
)  # fmt: skip


@given(st.dictionaries(st.sampled_from(sorted(ENV_DEFAULTS) + ["bogus"]), values, max_size=3))
def test_constructor_keywords(kwargs):
    try:
        env = HSVCentroidEnv(**kwargs)
    except (HSVError, ValueError):
        return
    given = kwargs.get("reward_weights") or {}
    w = {**ENV_DEFAULTS["reward_weights"], **{k: v for k, v in given.items() if v is not None}}
    lo = 1 - w["tracking"] - w["effort"] - w["variation"] - w["termination"]
    obs, info = env.reset(seed=0)
    assert np.isfinite(obs).all()
    _fly(env, [np.full(3, 0.3), np.full(3, -0.3)] * 5, lo)


def _option_dicts():
    keys = [(s, k) for s, ks in RESET_OPTIONS.items() for k in ks]

    @st.composite
    def build(draw):
        out: dict = {}
        for s, k in draw(st.lists(st.sampled_from(keys), max_size=3)):
            v = draw(values)
            if s:
                out.setdefault(s, {})[k] = v
            else:
                out[k] = v
        if draw(st.booleans()):
            out[draw(st.sampled_from(["bogus", "shift"]))] = draw(values)
        return out

    return build()


@given(_option_dicts(), st.integers(0, 3))
def test_reset_options(options, seed):
    env = HSVCentroidEnv()
    env.reset(seed=seed)
    env.step(np.zeros(3))
    before = _state(env)
    try:
        obs, info = env.reset(options=options)
    except (HSVError, ValueError):
        assert _state(env) == before
        return
    assert np.isfinite(obs).all()
    _fly(env, [np.full(3, 0.2)] * 10)


@given(st.lists(actions, min_size=1, max_size=6))
def test_actions(seq):
    env = HSVCentroidEnv(severity="severe")
    env.reset(seed=1)
    for a in seq:
        before = _state(env)
        try:
            t0 = time.perf_counter()
            obs, r, term, trunc, info = env.step(a)
            assert time.perf_counter() - t0 < STEP_TIME_BOUND_S
        except (HSVError, ValueError):
            assert _state(env) == before
            continue
        _assert_accepted_output(obs, r, term, info, lo=-50.25)
        if term:
            break


sim_keys = st.sampled_from(
    ["kappa", "substeps", "ixz", "thrust", "shift_profile", "shift_vector", "shift_onset",
     "shift_ramp_time", "shift_frequency", "aero_scale", "density_scale", "seed", "bogus"]
)  # fmt: skip


@given(st.dictionaries(sim_keys, values, max_size=3), st.lists(actions, max_size=4))
def test_simulator(config, commands):
    try:
        sim = Simulator(**config)
    except (HSVError, ValueError):
        return
    assert np.isfinite(sim.state_vector).all()
    for c in commands:
        before = pickle.dumps(sim)
        try:
            t0 = time.perf_counter()
            sim.step(c)
            assert time.perf_counter() - t0 < STEP_TIME_BOUND_S
        except (HSVError, ValueError):
            assert pickle.dumps(sim) == before
            continue
        # open loop the state may leave the envelope, but a step never hangs or crashes


gain_keys = st.sampled_from(
    ["lambda_p", "gamma", "k1_q", "k2_r", "rho", "phi", "sigma", "l_p", "x"]
)


@given(
    st.sampled_from(list(controllers.NAMES) + ["x", 3]),
    st.dictionaries(gain_keys, scalars, max_size=2),
    st.one_of(hostile_scalars, st.integers(1, 4)),
)
def test_controllers_and_batched(name, gains, n):
    try:
        c = controllers.make(name, **gains)
    except (HSVError, ValueError):
        return
    env = HSVCentroidEnv()
    obs, _ = env.reset(seed=2)
    for _ in range(5):
        a = c(obs)
        assert a.shape == (3,) and np.isfinite(a).all() and np.abs(a).max() <= 1
        obs, *_ = env.step(a)
    try:
        b = c.batched(n)
    except (HSVError, ValueError):
        return
    out = b(np.stack([obs] * len(b)))
    assert out.shape == (len(b), 3) and np.isfinite(out).all()


@pytest.fixture(scope="module")
def venv():
    pytest.importorskip("stable_baselines3")
    from hsv_env.sb3 import HSVVecEnv

    v = HSVVecEnv(2, seed=0)
    v.reset()
    return v


@settings(max_examples=25)
@given(st.sampled_from(sorted(ENV_DEFAULTS)), values)
def test_set_attr(venv, name, value):
    before = venv.get_attr(name)
    try:
        venv.set_attr(name, value)
    except (HSVError, ValueError):
        assert venv.get_attr(name) == before
        return
    obs = venv.reset()
    assert np.isfinite(obs).all()
    venv.step_async(np.zeros((2, 3)))
    obs, rewards, dones, infos = venv.step_wait()
    assert np.isfinite(obs).all() and np.isfinite(rewards).all()
    venv.set_attr(
        name, ENV_DEFAULTS[name] if name != "max_episode_steps" else _core.MAX_EPISODE_STEPS
    )
