"""The native vector env ``HSVCentroidVectorEnv``: sub-env i ≡ a single env seeded with seed + i,
across autoresets (NEXT_STEP and SAME_STEP), info layout, truncation, bad inputs, fuzzing."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from conftest import RECORD_KEYS, assert_same, random_actions
from gymnasium.vector import AutoresetMode

from hsv_env import _core
from hsv_env.errors import HSVError, InvalidInputError
from hsv_env.observation import OBS_BOUND, OBS_DIM
from hsv_env.vector import HSVCentroidVectorEnv

DOCUMENTED_INFO_KEYS = (*RECORD_KEYS, "reward_terms")
REWARD_TERMS = tuple(_core.REWARD_TERM_NAMES)


def _assert_record(vinfo, i, info, where=""):
    """The vector info row i equals the single env's info (bitwise)."""
    for k in RECORD_KEYS:
        v, s = np.asarray(vinfo[k][i]), np.asarray(info[k])
        assert v.shape == s.shape and np.array_equal(v, s), f"{where} {k}: {v} != {s}"
    for name in REWARD_TERMS:
        assert vinfo["reward_terms"][name][i] == info["reward_terms"][name], f"{where} {name}"


def _check_equivalence(n, seed, kwargs, max_steps, steps, scale, mode):
    same = mode == AutoresetMode.SAME_STEP
    venv = gym.make_vec(
        "HSVCentroid-v0",
        num_envs=n,
        max_episode_steps=max_steps,
        autoreset_mode=mode,
        **kwargs,
    )
    assert isinstance(venv, HSVCentroidVectorEnv)
    assert venv.metadata["autoreset_mode"] == mode
    singles = [gym.make("HSVCentroid-v0", max_episode_steps=max_steps, **kwargs) for _ in range(n)]
    vobs, vinfo = venv.reset(seed=seed)
    assert vobs.shape == (n, OBS_DIM) and vobs.dtype == np.float32
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=seed + i)
        assert_same(vobs[i], obs)
        _assert_record(vinfo, i, info, "reset")
        assert_same(vinfo["scenario"][i], info["scenario"])
    pending = [False] * n  # NEXT_STEP: the single episode ended, the vector resets next step
    resets, terminations, truncations = [0] * n, 0, 0
    acts = random_actions(seed, steps, (n, 3), scale)
    for t in range(steps):
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(acts[t])
        assert vrew.dtype == np.float64 and vterm.dtype == bool and vtrunc.dtype == bool
        for i, env in enumerate(singles):
            where = f"step {t} env {i}"
            if pending[i]:
                obs, info = env.reset()
                assert_same(vobs[i], obs)
                assert vrew[i] == 0.0 and not vterm[i] and not vtrunc[i], where
                _assert_record(vinfo, i, info, where)
                pending[i] = False
                resets[i] += 1
                continue
            obs, reward, terminated, truncated, info = env.step(acts[t, i])
            assert vrew[i] == reward, where
            assert vterm[i] == terminated, where
            # Both follow Gymnasium's TimeLimit: the limit step is truncated even if it also
            # left the envelope.
            assert vtrunc[i] == truncated, where
            _assert_record(vinfo, i, info, where)
            if terminated:
                terminations += 1
                assert vinfo["_termination_reason"][i], where
                assert vinfo["termination_reason"][i] == info["termination_reason"], where
            elif "_termination_reason" in vinfo:
                assert not vinfo["_termination_reason"][i], where
            done = terminated or truncated
            truncations += bool(truncated and not terminated)
            if same:
                if done:
                    assert vinfo["_final_obs"][i], where
                    assert_same(vinfo["final_obs"][i], obs)
                    obs, _ = env.reset()
                    resets[i] += 1
                elif "_final_obs" in vinfo:
                    assert not vinfo["_final_obs"][i], where
                assert_same(vobs[i], obs)
            else:
                assert "final_obs" not in vinfo
                assert_same(vobs[i], obs)
                pending[i] = done
    return resets, terminations, truncations


@pytest.mark.parametrize("n", [1, 3, 17])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_equals_single_envs_across_terminations(n, mode):
    resets, terminations, _ = _check_equivalence(
        n,
        seed=100 + n,
        kwargs={"severity": "severe"},
        max_steps=1000,
        steps=700,
        scale=1.0,
        mode=mode,
    )
    assert min(resets) >= 1 and terminations >= n


@pytest.mark.parametrize("n", [1, 3, 17])
def test_vector_equals_single_envs_across_truncations(n):
    resets, _, truncations = _check_equivalence(
        n,
        seed=7,
        kwargs={"severity": "mild", "obs_noise": 0.02, "aero_uncertainty": 0.1},
        max_steps=30,
        steps=100,
        scale=0.05,
        mode=AutoresetMode.NEXT_STEP,
    )
    assert min(resets) >= 3 and truncations >= 3 * n


def test_same_step_via_kwarg_string():
    venv = gym.make_vec(
        "HSVCentroid-v0", num_envs=2, autoreset_mode="SameStep", max_episode_steps=3
    )
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    venv.reset(seed=0)
    for _ in range(2):
        _, _, _, trunc, info = venv.step(np.zeros((2, 3), np.float32))
        assert not trunc.any() and "final_obs" not in info
    obs, rew, term, trunc, info = venv.step(np.zeros((2, 3), np.float32))
    assert trunc.all() and not term.any()
    assert info["_final_obs"].all() and info["final_obs"].shape == (2, OBS_DIM)
    assert np.all(info["t"] == pytest.approx(0.03))  # the record of the final step
    # the returned observation already is the first of the next episode
    obs2, _, _, trunc2, info2 = venv.step(np.zeros((2, 3), np.float32))
    assert not trunc2.any() and np.all(info2["t"] == pytest.approx(0.01))


def test_make_vec_defaults_and_info_layout():
    n = 3
    venv = gym.make_vec("HSVCentroid-v0", num_envs=n)
    assert isinstance(venv, HSVCentroidVectorEnv) and venv.num_envs == n
    assert venv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    single = gym.make("HSVCentroid-v0")
    assert venv.single_observation_space == single.observation_space
    assert venv.single_action_space == single.action_space
    assert venv.observation_space.shape == (n, OBS_DIM)
    assert venv.action_space.shape == (n, 3) and venv.action_space.dtype == np.float32
    obs, info = venv.reset(seed=0)
    assert venv.observation_space.contains(obs)
    for infos in (info, venv.step(venv.action_space.sample())[4]):
        assert set(DOCUMENTED_INFO_KEYS) <= set(infos)
        for k in DOCUMENTED_INFO_KEYS:
            mask = infos["_" + k]
            assert mask.dtype == bool and mask.shape == (n,) and mask.all()
        for k in ("rate", "rate_ref", "rate_error", "shift", "deflection"):
            assert infos[k].shape == (n, 3) and infos[k].dtype == np.float64
        for k in ("t", "alpha", "beta", "mu", "mach", "altitude"):
            assert infos[k].shape == (n,) and infos[k].dtype == np.float64
        assert set(infos["reward_terms"]) >= set(REWARD_TERMS)
        for name in REWARD_TERMS:
            assert infos["reward_terms"][name].shape == (n,)
    assert info["scenario"].shape == (n,) and info["_scenario"].all()
    assert all(s["severity"] == "moderate" for s in info["scenario"])


def _arrays(d, path=""):
    """Every numeric or boolean array of an info dict (nested dicts included), by key path."""
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _arrays(v, f"{path}{k}/")
        elif isinstance(v, np.ndarray) and v.dtype != object:
            yield f"{path}{k}", v


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_no_two_info_arrays_share_memory_within_or_across_steps(mode):
    venv = HSVCentroidVectorEnv(num_envs=5, autoreset_mode=mode)
    _, info = venv.reset(seed=0)
    steps = [info] + [venv.step(np.zeros((5, 3), np.float32))[4] for _ in range(2)]
    arrays = [(f"step {k}: {name}", a) for k, d in enumerate(steps) for name, a in _arrays(d)]
    assert len(arrays) > 3 * 60
    for i, (name_a, a) in enumerate(arrays):
        assert a.flags.writeable and a.flags.c_contiguous, name_a
        for name_b, b in arrays[i + 1 :]:
            assert not np.shares_memory(a, b), f"{name_a} and {name_b}"
    # writing every array of the last step leaves the one before it as it was
    before = [a.copy() for _, a in _arrays(steps[1])]
    for _, a in _arrays(steps[2]):
        a[...] = 0
    assert all(np.array_equal(a, b) for (_, a), b in zip(_arrays(steps[1]), before, strict=True))


def test_vector_env_truncates_itself_at_1000_steps():
    n = 3
    venv = gym.make_vec("HSVCentroid-v0", num_envs=n, severity="nominal", conditions="ideal")
    obs, _ = venv.reset(seed=0, options={"reference": {"kind": "zero"}})
    trim = obs[:, 22:25].copy()
    for k in range(1, 1001):
        obs, rew, term, trunc, info = venv.step(trim)
        assert not term.any()
        assert trunc.all() == (k == 1000) and trunc.any() == (k == 1000), k
    assert np.all(info["t"] == pytest.approx(10.0))
    obs, rew, term, trunc, info = venv.step(trim)  # NEXT_STEP: the reset step
    assert np.all(rew == 0.0) and not term.any() and not trunc.any() and np.all(info["t"] == 0.0)


def test_vector_small_max_episode_steps():
    venv = gym.make_vec("HSVCentroid-v0", num_envs=4, max_episode_steps=5, severity="nominal")
    venv.reset(seed=1)
    pattern = []
    for _ in range(12):
        _, _, term, trunc, _ = venv.step(np.zeros((4, 3), np.float32))
        assert not term.any()
        pattern.append(bool(trunc.all()) if trunc.any() else False)
    assert pattern == [False] * 4 + [True] + [False] * 5 + [True, False]


def test_unseeded_reset_and_seed_list():
    venv = gym.make_vec("HSVCentroid-v0", num_envs=3)
    obs, info = venv.reset()
    single_obs, single_info = gym.make("HSVCentroid-v0").reset()  # generator seeded with 0
    assert_same(obs[0], single_obs)
    assert_same(info["scenario"][0], single_info["scenario"])
    a = venv.reset(seed=[5, 6, 7])
    b = venv.reset(seed=5)
    assert_same(a[0], b[0])
    assert_same(list(a[1]["scenario"]), list(b[1]["scenario"]))
    c = venv.reset()
    assert not np.array_equal(c[0], b[0])


def test_scenario_of_a_sub_env_replays_in_a_single_env():
    venv = gym.make_vec("HSVCentroid-v0", num_envs=4, severity="severe", obs_noise=0.03)
    _, info = venv.reset(seed=3)
    env = gym.make("HSVCentroid-v0", severity="severe", obs_noise=0.03)
    obs, _ = env.reset(options=venv.scenario(2))
    assert venv.scenario(2) == info["scenario"][2]
    acts = random_actions(4, 60, (4, 3), 0.2)
    for a in acts:
        vobs, vrew, vterm, _, _ = venv.step(a)
        obs, rew, term, _, _ = env.step(a[2])
        assert not term
        assert_same(vobs[2], obs)
        assert vrew[2] == rew


def test_vector_env_is_not_picklable():
    venv = gym.make_vec("HSVCentroid-v0", num_envs=2)
    with pytest.raises(TypeError):
        pickle.dumps(venv)


# -- bad inputs --------------------------------------------------------------------------------
def _twins(n=3):
    venvs = [
        gym.make_vec("HSVCentroid-v0", num_envs=n, severity="severe", obs_noise=0.02) for _ in "ab"
    ]
    pre = random_actions(5, 15, (n, 3))
    for v in venvs:
        v.reset(seed=9)
        for a in pre:
            v.step(a)
    return venvs


def _assert_twins_agree(venv, twin, n=3):
    for a in random_actions(6, 300, (n, 3)):
        assert_same(venv.step(a), twin.step(a))
    assert_same(venv.reset()[0], twin.reset()[0])


def _assert_invalid(excinfo, key):
    exc = excinfo.value
    assert isinstance(exc, ValueError) and isinstance(exc, HSVError)
    assert key in str(exc), f"{key!r} not in {str(exc)!r}"


@pytest.mark.parametrize("row", [0, 2])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_in_one_row_raises_and_changes_nothing(row, bad):
    venv, twin = _twins()
    a = np.zeros((3, 3))
    a[row, 1] = bad
    with pytest.raises(ValueError) as excinfo:
        venv.step(a)
    _assert_invalid(excinfo, "actions")
    _assert_twins_agree(venv, twin)


@pytest.mark.parametrize("shape", [(3,), (9,), (3, 2), (4, 3), (2, 3), (1, 3, 3), ()])
def test_wrong_action_shape_raises_and_changes_nothing(shape):
    venv, twin = _twins()
    with pytest.raises(ValueError) as excinfo:
        venv.step(np.zeros(shape))
    _assert_invalid(excinfo, "actions")
    _assert_twins_agree(venv, twin)


@pytest.mark.parametrize("bad", [[["a", "b", "c"]] * 3, "abc", {"x": 1}])
def test_non_numeric_actions_raise_and_change_nothing(bad):
    venv, twin = _twins()
    with pytest.raises(ValueError) as excinfo:
        venv.step(bad)
    _assert_invalid(excinfo, "actions")
    _assert_twins_agree(venv, twin)


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"bogus": 1}, "bogus"),
        ({"shift": {"vector": [0.1, 0.2]}}, "vector"),
        ({"shift": {"profile": "wobble"}}, "profile"),
        ({"shift": {"profile": "step", "vector": [2.5, 0, 0]}}, "vector"),
        ({"shift": {"onset": -0.5}}, "onset"),
        (
            {"reference": {"kind": "sine", "amplitude": [3, 0, 0], "frequency": [0.05, 0.2, 0.2]}},
            "amplitude",
        ),
    ],
)
def test_bad_reset_options_raise_and_change_nothing(options, key):
    venv, twin = _twins()
    with pytest.raises(ValueError) as excinfo:
        venv.reset(seed=1, options=options)
    _assert_invalid(excinfo, key)
    _assert_twins_agree(venv, twin)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"num_envs": 0}, "num_envs"),
        ({"num_envs": 2, "autoreset_mode": "Disabled"}, "autoreset_mode"),
        ({"num_envs": 2, "render_mode": "rgb_array"}, "render_mode"),
        ({"num_envs": 2, "max_episode_steps": 0}, "max_episode_steps"),
        ({"num_envs": 2, "kappa": 0.0}, "kappa"),
        ({"num_envs": 2, "severity": "extreme"}, "severity"),
        ({"num_envs": 2, "bogus_kw": 1}, "bogus_kw"),
    ],
)
def test_bad_constructor_arguments(kwargs, key):
    with pytest.raises(ValueError) as excinfo:
        HSVCentroidVectorEnv(**kwargs)
    _assert_invalid(excinfo, key)


def test_bad_seeds_raise():
    venv, twin = _twins()
    for seed in (-1, [1, 2], [1, 3, 5], "a"):
        with pytest.raises(ValueError) as excinfo:
            venv.reset(seed=seed)
        _assert_invalid(excinfo, "seed")
    _assert_twins_agree(venv, twin)


# -- fuzzing -----------------------------------------------------------------------------------
def test_fuzz_vector_100k_steps_all_severities():
    n, steps = 64, 400
    reasons = set(_core.TERMINATION_REASONS)
    rng = np.random.default_rng(99)
    total, terminations = 0, 0
    seen_reasons = set()
    for k, severity in enumerate(("nominal", "mild", "moderate", "severe")):
        venv = gym.make_vec(
            "HSVCentroid-v0",
            num_envs=n,
            severity=severity,
            obs_noise=0.02 * k,
            aero_uncertainty=0.1 * k,
            conditions=("realistic", "ideal")[k % 2],
            max_episode_steps=250,
            autoreset_mode=AutoresetMode.SAME_STEP if k % 2 else AutoresetMode.NEXT_STEP,
        )
        space = venv.observation_space
        obs, _ = venv.reset(seed=1000 * k)
        assert space.contains(obs)
        for _ in range(steps):
            scale = rng.choice([0.1, 1.0, 4.0])
            obs, rew, term, trunc, info = venv.step(rng.uniform(-scale, scale, (n, 3)))
            total += n
            assert obs.dtype == np.float32 and np.isfinite(obs).all()
            assert np.all(np.abs(obs) <= OBS_BOUND) and space.contains(obs)
            assert np.isfinite(rew).all()
            # term & trunc together only on the limit step (Gymnasium TimeLimit semantics)
            assert not (term & trunc & (info["t"] < 250 * 0.01 - 1e-9)).any()
            for key in ("rate", "alpha", "mach", "altitude", "deflection", "shift"):
                assert np.isfinite(info[key]).all()
            if term.any():
                terminations += int(term.sum())
                assert np.array_equal(info["_termination_reason"], term)
                for i in np.flatnonzero(term):
                    assert info["termination_reason"][i] in reasons
                    seen_reasons.add(info["termination_reason"][i])
                assert np.all(info["reward_terms"]["termination"][term] == -50.0)
            if "final_obs" in info:
                fo = info["final_obs"][info["_final_obs"]]
                assert np.isfinite(fo).all() and np.all(np.abs(fo) <= OBS_BOUND)
                assert np.array_equal(info["_final_obs"], term | trunc)
    assert total >= 100_000
    assert terminations > 100 and len(seen_reasons) >= 2


def test_errors_are_hsv_errors():
    assert issubclass(InvalidInputError, ValueError) and issubclass(InvalidInputError, HSVError)


# -- the info level ----------------------------------------------------------------------------
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_minimal_info_flies_the_full_env_and_reports_its_ends(mode):
    n = 6
    kw = dict(num_envs=n, max_episode_steps=40, autoreset_mode=mode, severity="severe")
    full, minimal = HSVCentroidVectorEnv(**kw), HSVCentroidVectorEnv(info="minimal", **kw)
    o_full, i_full = full.reset(seed=3)
    o_min, i_min = minimal.reset(seed=3)
    assert np.array_equal(o_full, o_min)
    assert set(i_min) == set(i_full)  # reset's info is the full one at every level
    rng = np.random.default_rng(3)
    ends = terminations = 0
    for _ in range(120):
        a = rng.uniform(-1.0, 1.0, (n, 3))
        f, m = full.step(a), minimal.step(a)
        for x, y in zip(f[:4], m[:4], strict=True):
            assert np.array_equal(x, y)
        term, trunc, info_f, info_m = f[2], f[3], f[4], m[4]
        expected = set()
        if term.any():
            terminations += 1
            expected |= {"termination_reason", "_termination_reason"}
            assert np.array_equal(info_m["_termination_reason"], info_f["_termination_reason"])
            assert list(info_m["termination_reason"]) == list(info_f["termination_reason"])
        if mode == AutoresetMode.SAME_STEP and (term.any() or trunc.any()):
            ends += 1
            expected |= {"final_obs", "_final_obs"}
            assert np.array_equal(info_m["final_obs"], info_f["final_obs"])
            assert np.array_equal(info_m["_final_obs"], info_f["_final_obs"])
        assert set(info_m) == expected
    assert terminations > 0 and (ends > 0 or mode == AutoresetMode.NEXT_STEP)


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_minimal_info_core_builds_the_full_records_on_demand(mode):
    # With info="minimal" the core builds a sub-env's record only when it is read; what it
    # reports must be the full batch's record of the same call, a SAME_STEP episode's final
    # step included (its state is replaced by the autoreset).
    n = 6
    kw = dict(severity="severe")
    full = _core.EnvBatch(kw, n, 11, 25, mode)
    minimal = _core.EnvBatch(dict(kw, info="minimal"), n, 11, 25, mode)
    rng = np.random.default_rng(11)
    ends = 0
    for k in range(80):
        a = rng.uniform(-1.0, 1.0, (n, 3))
        f, m = full.step(a), minimal.step(a)
        for x, y in zip(f, m, strict=True):
            assert np.array_equal(x, y)
        ends += int(f[2].sum() + f[3].sum())
        assert np.array_equal(full.termination_codes(), minimal.termination_codes())
        assert np.array_equal(full.rate_errors(), minimal.rate_errors())
        if k % 2 == 0 or f[2].any() or f[3].any():
            assert_same(full.infos(True), minimal.infos(True), f"step {k}")
    assert ends >= n


def test_info_level_is_checked_and_exported():
    assert _core.ENV_DEFAULTS["info"] == "full"
    assert HSVCentroidVectorEnv(num_envs=2)._core.info_level == "full"
    assert HSVCentroidVectorEnv(num_envs=2, info="minimal")._core.info_level == "minimal"
    for bad in ("none", 1, True, "FULL"):
        with pytest.raises(InvalidInputError, match="info"):
            HSVCentroidVectorEnv(num_envs=2, info=bad)


def test_minimal_info_single_env_keeps_only_the_termination_reason():
    from hsv_env.envs import HSVCentroidEnv

    full, minimal = (
        HSVCentroidEnv(severity="severe"),
        HSVCentroidEnv(severity="severe", info="minimal"),
    )
    full.reset(seed=5)
    _, reset_info = minimal.reset(seed=5)
    assert "scenario" in reset_info and "rate" in reset_info
    rng = np.random.default_rng(5)
    for _ in range(400):
        a = rng.uniform(-1.0, 1.0, 3)
        f, m = full.step(a), minimal.step(a)
        assert np.array_equal(f[0], m[0]) and f[1:4] == m[1:4]
        if f[2]:
            assert m[4] == {"termination_reason": f[4]["termination_reason"]}
            break
        assert m[4] == {}
    else:
        pytest.fail("no episode ended: the test flies nothing it checks")
    with pytest.raises(InvalidInputError, match="info"):
        HSVCentroidEnv(info="minimal", render_mode="rgb_array")
