"""Custom training distributions (docs/env.md): the ``conditions`` dict, altitude weights,
``set_conditions`` on the single env, the native vector env and the SB3 adapter, validation,
determinism and replay."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hsv_env import _core
from hsv_env.envs import HSVCentroidEnv
from hsv_env.errors import InvalidInputError
from hsv_env.sb3 import HSVVecEnv
from hsv_env.vector import HSVCentroidVectorEnv

THIN_AIR = {"altitude": (26000.0, 43000.0), "altitude_weights": [(38000.0, 43000.0, 1.0)]}


def _altitudes(env: HSVCentroidEnv, n: int) -> list[float]:
    return [env.reset()[1]["scenario"]["initial"]["altitude"] for _ in range(n)]


def test_all_the_weight_on_the_thin_air_band():
    env = HSVCentroidEnv(conditions=THIN_AIR)
    env.reset(seed=0)
    h = _altitudes(env, 200)
    assert all(38000.0 <= x <= 43000.0 for x in h)
    assert min(h) < 38500.0 and max(h) > 42500.0  # uniform within the band


def test_weights_shift_the_share_of_the_band():
    # 3:1 on [38, 42] km: 75 % of the episodes there, against 25 % for the realistic set
    weighted = {"altitude_weights": [(26000.0, 38000.0, 1.0), (38000.0, 42000.0, 3.0)]}
    shares = []
    for conditions in (weighted, "realistic"):
        env = HSVCentroidEnv(conditions=conditions)
        env.reset(seed=1)
        h = np.array(_altitudes(env, 600))
        shares.append(float(np.mean(h >= 38000.0)))
    # binomial std about 0.018: 0.08 is more than four of them
    assert abs(shares[0] - 0.75) < 0.08 and abs(shares[1] - 0.25) < 0.08, shares


def test_a_dict_overrides_its_base_and_fixes_the_sensors():
    env = HSVCentroidEnv(conditions={"base": "ideal", "rate_noise": 0.03, "bank": (4.0, 4.0)})
    _, info = env.reset(seed=2)
    s = info["scenario"]
    assert s["initial"]["altitude"] == 33000.0 and s["initial"]["velocity"] == 4590.0
    assert s["initial"]["bank"] == 4.0
    assert s["sensors"]["rate_noise"] == 0.03 and s["sensors"]["angle_noise"] == 0.0
    assert s["uncertainty"]["aero"] == [1.0] * 6
    realistic = HSVCentroidEnv(conditions={"rate_noise": 0.0, "altitude_noise": 0.0})
    s = realistic.reset(seed=2)[1]["scenario"]
    assert s["sensors"]["rate_noise"] == 0.0 and s["sensors"]["altitude_noise"] == 0.0
    assert s["sensors"]["angle_noise"] == _core.CONDITION_SETS["realistic"]["angle_noise"]


def test_the_reset_option_takes_a_dict_for_one_episode():
    env = HSVCentroidEnv()
    env.reset(seed=3)
    _, info = env.reset(options={"conditions": {"altitude": (41000.0, 41000.0)}})
    assert info["scenario"]["initial"]["altitude"] == 41000.0
    assert info["scenario"]["conditions"]["altitude"] == [41000.0, 41000.0]
    _, info = env.reset()
    assert info["scenario"]["conditions"] == "realistic"


@pytest.mark.parametrize(
    ("conditions", "key"),
    [
        ({"altitude": (10.0, 20.0)}, "conditions.altitude"),
        ({"altitude": (30000.0, 20000.0)}, "conditions.altitude"),
        ({"altitude": "high"}, "conditions.altitude"),
        ({"altitude_weights": [(20000.0, 30000.0, 1.0)]}, "conditions.altitude_weights"),
        ({"altitude_weights": [(30000.0, 31000.0, -1.0)]}, "conditions.altitude_weights"),
        ({"altitude_weights": [(30000.0, 31000.0, 0.0)]}, "conditions.altitude_weights"),
        ({"altitude_weights": [(30000.0, 31000.0)]}, "conditions.altitude_weights[0]"),
        ({"altitude_weights": [(30000.0, 31000.0, 1.0)] * 17}, "conditions.altitude_weights"),
        ({"mach": (11.0, 12.0), "airspeed": (4000.0, 4100.0)}, "conditions.mach"),
        ({"mach": (11.0, 30.0)}, "conditions.mach"),
        ({"alpha": (-3.0, 0.0)}, "conditions.alpha"),
        ({"rate_noise": -0.1}, "conditions.rate_noise"),
        ({"rate_noise": True}, "conditions.rate_noise"),
        ({"rate_bias": -0.1}, "conditions.rate_bias"),
        ({"aero_factor": (0.2, 1.0)}, "conditions.aero_factor"),
        ({"base": "nice"}, "conditions.base"),
        ({"altitud": (26000.0, 42000.0)}, "conditions.altitud"),
        ({1: 2}, "conditions"),
        ("nice", "conditions"),
        (3, "conditions"),
    ],
)
def test_bad_conditions_raise_naming_the_key_and_change_nothing(conditions, key):
    with pytest.raises(InvalidInputError, match=rf"^invalid {re.escape(key)}[:\s]") as e:
        HSVCentroidEnv(conditions=conditions)
    assert isinstance(e.value, ValueError)
    env, twin = HSVCentroidEnv(conditions=THIN_AIR), HSVCentroidEnv(conditions=THIN_AIR)
    env.reset(seed=4)
    twin.reset(seed=4)
    with pytest.raises(InvalidInputError, match=rf"^invalid {re.escape(key)}[:\s]"):
        env.set_conditions(conditions)
    with pytest.raises(InvalidInputError, match=rf"^invalid {re.escape(key)}[:\s]"):
        env.reset(options={"conditions": conditions})
    assert env.conditions == twin.conditions
    assert env.reset()[1]["scenario"] == twin.reset()[1]["scenario"]


def _trajectory(env: HSVCentroidEnv, options: dict | None, steps: int = 60):
    obs, info = env.reset(options=options) if options else env.reset(seed=5)
    out = [obs]
    for k in range(steps):
        obs, reward, term, trunc, info = env.step(np.array([0.01, -0.01 * (k % 3), 0.0]))
        out += [obs, np.array([reward]), info["rate"], info["measured"]["rate"]]
        if term or trunc:
            break
    return out


def test_a_custom_episode_replays_bit_for_bit():
    env = HSVCentroidEnv(conditions={**THIN_AIR, "rate_noise": 0.05, "bank": (-10.0, 10.0)})
    first = _trajectory(env, None)
    scenario = env.scenario
    assert isinstance(scenario["conditions"], dict)
    again = _trajectory(HSVCentroidEnv(conditions="ideal"), scenario)
    assert len(first) == len(again)
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a, b)


def test_set_conditions_on_the_single_env_draws_what_an_env_of_that_set_draws():
    env = HSVCentroidEnv()
    env.reset(seed=6)
    env.reset()
    env.set_conditions(THIN_AIR)
    twin = HSVCentroidEnv(conditions=THIN_AIR)
    twin.reset(seed=6)
    twin.reset()
    for _ in range(5):
        assert env.reset()[1]["scenario"] == twin.reset()[1]["scenario"]


def test_vector_env_set_conditions_applies_at_each_sub_envs_next_reset():
    n, steps = 3, 7
    venv = gym.make_vec("HSVCentroid-v0", num_envs=n, max_episode_steps=steps)
    assert isinstance(venv, HSVCentroidVectorEnv)
    _, info = venv.reset(seed=10)
    before = [venv.scenario(i) for i in range(n)]
    venv.set_conditions(THIN_AIR)
    assert venv.scenario(0) == before[0]  # the running episodes are unchanged
    assert venv.conditions["altitude_weights"] == [[38000.0, 43000.0, 1.0]]
    a = np.zeros((n, 3), dtype=np.float32)
    for _ in range(steps + 1):  # truncation at `steps`, NEXT_STEP autoreset on the step after
        venv.step(a)
    # sub-env i: what a single env of the new set draws at its second episode after seed + i
    for i in range(n):
        single = HSVCentroidEnv(conditions=THIN_AIR)
        single.reset(seed=10 + i)
        want = single.reset()[1]["scenario"]
        assert venv.scenario(i) == want
        assert 38000.0 <= want["initial"]["altitude"] <= 43000.0
    with pytest.raises(InvalidInputError, match="^invalid conditions.altitude:"):
        venv.set_conditions({"altitude": (0.0, 1.0)})
    assert venv.conditions["altitude"] == [26000.0, 43000.0]
    venv.close()


def test_sb3_set_conditions_and_env_method():
    n, steps = 2, 5
    venv = HSVVecEnv(n, seed=20, max_episode_steps=steps)
    venv.reset()
    a = np.zeros((n, 3), dtype=np.float32)
    assert venv.env_method("set_conditions", THIN_AIR) == [None] * n
    assert venv.get_attr("conditions")[0]["altitude_weights"] == [[38000.0, 43000.0, 1.0]]
    for _ in range(steps):  # SAME_STEP: the autoreset happens in the last of these steps
        _, _, dones, _ = venv.step(a)
    assert dones.all()
    for i in range(n):
        single = HSVCentroidEnv(conditions=THIN_AIR)
        single.reset(seed=20 + i)
        assert venv.reset_infos[i]["scenario"] == single.reset()[1]["scenario"]
    with pytest.raises(InvalidInputError, match="share one configuration"):
        venv.env_method("set_conditions", "ideal", indices=[0])
    with pytest.raises(InvalidInputError, match="^invalid conditions.rate_noise:"):
        venv.set_conditions({"rate_noise": 99.0})
    assert venv.get_attr("conditions")[1]["altitude"] == [26000.0, 43000.0]
    venv.set_conditions("ideal")
    venv.reset()
    assert venv.scenario(0)["initial"]["altitude"] == 33000.0


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    bins=st.lists(
        st.tuples(
            st.floats(26000.0, 42000.0),
            st.floats(0.0, 4000.0),
            st.sampled_from([0.0, 0.5, 1.0, 7.0]),
        ),
        min_size=1,
        max_size=_core.MAX_ALTITUDE_BINS,
    ),
    seed=st.integers(0, 2**32),
)
def test_drawn_altitudes_lie_in_bins_of_positive_weight(bins, seed):
    rows = [(lo, min(lo + w, 42000.0), weight) for lo, w, weight in bins]
    conditions = {"altitude_weights": rows}
    if sum(r[2] for r in rows) == 0.0:
        with pytest.raises(InvalidInputError, match="^invalid conditions.altitude_weights:"):
            _core.Env({"conditions": conditions}, seed)
        return
    env = _core.Env({"conditions": conditions}, seed)
    for _ in range(20):
        h = env.reset(None, None)[1]["scenario"]["initial"]["altitude"]
        assert any(lo <= h <= hi and w > 0 for lo, hi, w in rows), (h, rows)


def test_a_custom_set_survives_pickling_and_copies():
    import copy
    import pickle

    env = HSVCentroidEnv(conditions=THIN_AIR)
    env.reset(seed=7)
    env.set_conditions({"base": "ideal", "rate_noise": 0.02})
    clones = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    want = env.reset()[1]["scenario"]
    for c in clones:
        assert c.conditions == env.conditions
        assert c.reset()[1]["scenario"] == want
    assert want["initial"]["altitude"] == 33000.0 and want["sensors"]["rate_noise"] == 0.02
