"""Actuator faults and transport delay (docs/model.md §7.1, docs/benchmark.md §3.2) through the
Python API: HSVCentroidFaults-v0 passes both env checkers, its episodes replay from
``info["scenario"]``, the vector env equals single envs, bad values are rejected naming the key,
and HSVCentroid-v0's shipped suites replay value for value (no fault or delay is drawn from the
env generator)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import assert_same, random_actions
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import hsv_env
from hsv_env import _core
from hsv_env import evaluation as ev
from hsv_env.envs import HSVCentroidEnv
from hsv_env.errors import InvalidInputError

FAULTS = hsv_env.FAULTS_ENV_ID
FAULT_KEYS = ("kind", "surface", "onset", "effectiveness", "offset", "rate_factor")


def test_checkers_pass_on_the_faults_env_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(gym.make(FAULTS).unwrapped)
        sb3_check_env(gym.make(FAULTS))


def test_the_faults_env_draws_the_documented_distribution():
    env = gym.make(FAULTS)
    kinds, surfaces, delays, sev = [], [], [], []
    for seed in range(400):
        _, info = env.reset(seed=seed)
        sc = info["scenario"]
        f = sc["fault"]
        assert set(f) == set(FAULT_KEYS)
        kinds.append(f["kind"])
        surfaces.append(f["surface"])
        delays.append(sc["delay"])
        sev.append(sc["severity"])
        if f["kind"] != "none":
            assert 1.0 <= f["onset"] <= 6.0
        if f["kind"] == "effectiveness":
            assert 0.5 <= f["effectiveness"] <= 0.8
            assert f["offset"] == 0.0 and f["rate_factor"] == 1.0
        elif f["kind"] == "stuck":
            assert -3.0 <= f["offset"] <= 3.0
            assert f["surface"] != "rudder"  # narrowed out: no entry flies a stuck rudder
            assert f["effectiveness"] == 1.0 and f["rate_factor"] == 1.0
        elif f["kind"] == "rate_limit":
            assert 0.2 <= f["rate_factor"] <= 0.5
        assert info["fault"] == {"kind": f["kind"], "surface": f["surface"], "active": False}
    frac = {k: kinds.count(k) / len(kinds) for k in _core.FAULT_KINDS}
    # none 10 %, effectiveness 30 %, rate_limit 30 %: 1/7, 3/7, 3/7; stuck narrowed out
    assert 0.09 < frac["none"] < 0.2 and frac["stuck"] == 0.0
    assert all(0.35 < frac[k] < 0.51 for k in ("effectiveness", "rate_limit"))
    assert set(delays) == {0, 1}
    assert set(sev) == {"mild", "moderate", "severe"}
    assert {s for s, k in zip(surfaces, kinds, strict=True) if k != "none"} == set(_core.SURFACES)
    # an explicit stuck fault draws an elevon (the stuck rudder is narrowed out of the draw)
    stuck = {env.reset(seed=s, options={"fault": {"kind": "stuck"}})[1]["scenario"]["fault"]["surface"]
             for s in range(60)}  # fmt: skip
    assert stuck == {"right_elevon", "left_elevon"}


def test_faults_episode_replays_bit_for_bit_and_the_fault_switches_on():
    env = gym.make(FAULTS)
    _, info = env.reset(seed=5, options={"fault": {"kind": "stuck", "onset": 0.5}})
    sc = info["scenario"]
    assert sc["fault"]["kind"] == "stuck" and sc["fault"]["onset"] == 0.5
    other = gym.make("HSVCentroid-v0")
    _, info2 = other.reset(seed=123, options=sc)
    assert info2["scenario"] == sc
    acts = random_actions(0, 120, (3,), 0.2)
    for k, a in enumerate(acts):
        o1, r1, t1, _, i1 = env.step(a)
        o2, r2, t2, _, i2 = other.step(a)
        assert_same(o1, o2)
        assert r1 == r2 and t1 == t2
        assert_same(i1["deflection"], i2["deflection"])
        assert i1["fault"] == i2["fault"]
        assert i1["fault"]["active"] == (k + 1 >= 50)
        if t1:
            break


def test_vector_env_equals_single_envs_with_faults():
    n, seed = 4, 11
    venv = gym.make_vec(FAULTS, num_envs=n)
    singles = [gym.make(FAULTS) for _ in range(n)]
    _, vinfo = venv.reset(seed=seed)
    for i, e in enumerate(singles):
        _, info = e.reset(seed=seed + i)
        assert_same(vinfo["scenario"][i], info["scenario"])
    assert any(vinfo["scenario"][i]["fault"]["kind"] != "none" for i in range(n))
    acts = random_actions(seed, 200, (n, 3), 0.2)
    for t in range(200):
        vobs, vrew, vterm, _, vinfo = venv.step(acts[t])
        for i, e in enumerate(singles):
            obs, rew, term, _, info = e.step(acts[t][i])
            assert_same(vobs[i], obs)
            assert vrew[i] == rew and vterm[i] == term
            assert_same(vinfo["deflection"][i], info["deflection"])
            assert vinfo["fault"]["active"][i] == info["fault"]["active"]
            assert vinfo["fault"]["kind"][i] == info["fault"]["kind"]
            if term:
                e.reset()


def test_delay_holds_the_trim_command_then_plays_the_actions_late():
    env = HSVCentroidEnv(conditions="ideal")
    d = 3
    _, info = env.reset(seed=0, options={"delay": d, "reference": {"kind": "zero"}})
    trim = np.degrees(info["deflection"]).copy()
    step = np.array([0.0, 0.0, 0.25], np.float32)  # a 5° rudder step
    rud = []
    for _ in range(8):
        *_, info = env.step(step)
        rud.append(np.degrees(info["deflection"][2]))
    # steps 0 … d−1 fly the trim (the rudder stays at 0), the step reaches the rudder at step d
    assert rud[: d] == [trim[2]] * d
    assert rud[d] > 1.0


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"fault": {"effectiveness": 1.5}}, "fault.effectiveness"),
        ({"fault": {"rate_factor": 0.0}}, "fault.rate_factor"),
        ({"fault": {"offset": 90.0}}, "fault.offset"),
        ({"fault": {"onset": -1.0}}, "fault.onset"),
        ({"fault": {"kind": "jammed"}}, "fault.kind"),
        ({"fault": {"surface": "canard"}}, "fault.surface"),
        ({"fault": {"kind": "stuck", "effectiveness": 0.5}}, "fault.effectiveness"),
        ({"fault": {"bogus": 1}}, "fault.bogus"),
        ({"delay": 11}, "delay"),
        ({"delay": 1.5}, "delay"),
    ],
)
def test_bad_fault_options_raise_naming_the_key_and_change_nothing(options, key):
    env = gym.make(FAULTS)
    _, info = env.reset(seed=1)
    before = env.unwrapped.scenario
    with pytest.raises(InvalidInputError, match=key.replace(".", r"\.")) as e:
        env.reset(options=options)
    assert "\n" not in str(e.value)
    assert env.unwrapped.scenario == before


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"fault_weights": {"stuck": -1.0}}, "fault_weights"),
        ({"fault_weights": {"jammed": 1.0}}, "fault_weights"),
        ({"delay_steps": (3, 1)}, "delay_steps"),
        ({"delay_steps": (0, 11)}, "delay_steps"),
        ({"delay_steps": (0.0, 1.0)}, "delay_steps"),
    ],
)
def test_bad_fault_arguments_raise_naming_the_key(kwargs, key):
    with pytest.raises(InvalidInputError, match=key):
        HSVCentroidEnv(**kwargs)


def test_keys_that_do_not_apply_are_accepted_at_their_defaults():
    env = HSVCentroidEnv()
    opts = {"fault": {"kind": "rate_limit", "surface": "rudder", "onset": 2.0, "effectiveness": 1.0,
                      "offset": 0.0, "rate_factor": 0.3}}  # fmt: skip
    _, info = env.reset(seed=0, options=opts)
    assert info["scenario"]["fault"] == opts["fault"]


@pytest.mark.parametrize("name", ["public", "ideal"])
def test_shipped_suites_replay_value_for_value(name):
    """HSVCentroid-v0 draws no fault and no delay: re-drawing a shipped suite's episodes from their
    seeds gives every shipped value, with the fault and delay at their defaults."""
    suite = ev.load_suite(name)
    envs = {}
    for e in suite["episodes"][::7]:
        key = (e["severity"], suite["conditions"])
        env = envs.setdefault(key, HSVCentroidEnv(severity=e["severity"], conditions=key[1]))
        _, info = env.reset(seed=e["seed"])
        got = dict(info["scenario"])
        assert got.pop("fault") == {"kind": "none", "surface": "right_elevon", "onset": 0.0,
                                    "effectiveness": 1.0, "offset": 0.0, "rate_factor": 1.0}  # fmt: skip
        assert got.pop("delay") == 0
        shipped = {k: v for k, v in e["options"].items() if k not in ("fault", "delay")}
        assert got == shipped, e["id"]


def test_feasibility_grid_sets_the_cell_and_counts_successes():
    from hsv_env import entries
    from hsv_env import faults as fg
    from hsv_env.suites import TUNING_SEED_MIN

    grid = fg.cells(["stuck", "delay"], surfaces=["left_elevon"], conditions=[(42.0, 18.0)],
                    values={"stuck": [2.0], "delay": [3.0]})  # fmt: skip
    assert [(c.kind, c.surface, c.value) for c in grid] == [("stuck", "left_elevon", 2.0), ("delay", "-", 3.0)]
    eps = fg.episodes(grid, 2)
    assert all(e["seed"] >= TUNING_SEED_MIN for e in eps)
    for e in eps[:2]:
        o = e["options"]
        assert o["fault"]["kind"] == "stuck" and o["fault"]["offset"] == 2.0
        assert o["initial"]["altitude"] == 42_000.0
    assert eps[2]["options"]["fault"]["kind"] == "none" and eps[2]["options"]["delay"] == 3
    _, info = HSVCentroidEnv().reset(options=eps[0]["options"])
    assert abs(info["mach"] - 18.0) < 1e-9
    rows, results = fg.run_grid({"tsmc": entries.make("tsmc")}, grid, 2)
    assert [r["episodes"] for r in rows] == [2, 2]
    assert rows[0]["successes"] == sum(r.success for r in results["tsmc"][:2])
    assert "| left_elevon | 42 | 18 |" in fg.markdown(rows, ["tsmc"])
