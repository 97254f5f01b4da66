"""The attitude task HSVCentroidAttitude-v0 (docs/attitude.md): the checkers, replay from
``info["scenario"]``, the vector env and the SB3 adapter against the single env, its options,
its metrics and the two-loop baselines."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import hsv_env
from hsv_env import _core, controllers
from hsv_env import evaluation as ev
from hsv_env.envs import HSVCentroidAttitudeEnv, HSVCentroidEnv
from hsv_env.errors import InvalidInputError
from hsv_env.observation import ATTITUDE_OBS_SCALES, ATTITUDE_SLICES

ID = "HSVCentroidAttitude-v0"


def _rollout(env, n, action=(0.0, 0.02, 0.0)):
    a = np.asarray(action, dtype=np.float32)
    out = []
    for _ in range(n):
        obs, r, term, trunc, info = env.step(a)
        out.append((obs.copy(), r, term, trunc))
        if term or trunc:
            break
    return out


def test_registered_with_its_time_limit_and_passes_both_checkers():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(ID)
    assert env.spec.max_episode_steps == _core.ATTITUDE_EPISODE_STEPS == 2000
    assert env.observation_space.dtype == np.float32 and env.observation_space.shape == (25,)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
        sb3_check_env(gym.make(ID))
    obs, info = env.reset(seed=1)
    _, r, term, trunc, info = env.step(env.action_space.sample())
    assert type(r) is float and type(term) is bool and type(trunc) is bool
    assert set(info) >= {"angle_ref", "angle_error", "rate", "scenario"} - {"scenario"}
    assert "angle_error" in info["measured"]


def test_truncated_at_the_time_limit_and_terminated_on_envelope_exit():
    env = gym.make(ID)
    env.reset(seed=2)
    steps = _rollout(env, 3000, action=(0.0, 0.0, 0.0))
    assert steps[-1][2] and not steps[-1][3]  # open loop, unstable: leaves the envelope
    pol = controllers.make("attitude:indi")
    obs, _ = env.reset(seed=2)
    pol.reset()
    steps = 0
    trunc = False
    while not trunc:
        obs, _, term, trunc, _ = env.step(pol(obs).astype(np.float32))
        steps += 1
        assert not term
    assert steps == 2000


def test_scenario_replays_bit_for_bit_and_vector_env_equals_single():
    env = gym.make(ID, severity="severe")
    _, info = env.reset(seed=7)
    sc = info["scenario"]
    assert set(sc["reference"]) == {"kind", "amplitude", "times", "levels", "frequency"}
    a = _rollout(env, 300)
    env2 = gym.make(ID)
    _, info2 = env2.reset(options=sc)
    assert info2["scenario"] == sc
    b = _rollout(env2, 300)
    assert all(np.array_equal(x[0], y[0]) and x[1] == y[1] for x, y in zip(a, b, strict=True))
    venv = gym.make_vec(ID, num_envs=3, severity="severe", vectorization_mode="vector_entry_point")
    vobs, vinfo = venv.reset(seed=7)
    single = HSVCentroidAttitudeEnv(severity="severe")
    for i in range(3):
        o, _ = single.reset(seed=7 + i)
        assert np.array_equal(vobs[i], o)
    act = np.tile(np.array([0.0, 0.02, 0.0], np.float32), (3, 1))
    o0, _ = single.reset(seed=7)
    for _ in range(50):
        vobs, vr, *_ = venv.step(act)
        o0, r0, *_ = single.step(act[0])
        assert np.array_equal(vobs[0], o0) and vr[0] == r0
    from hsv_env.sb3 import HSVVecEnv

    sb = HSVVecEnv(2, seed=7, severity="severe", task="attitude")
    assert np.array_equal(sb.reset()[0], HSVCentroidAttitudeEnv(severity="severe").reset(seed=7)[0])
    assert sb._max_steps == 2000


def test_observation_holds_the_angle_reference_and_errors():
    env = HSVCentroidAttitudeEnv(conditions="ideal")
    opts = {"reference": {"kind": "step", "amplitude": [2.0, 0.3, 10.0], "times": [0.5, 8.0, 9.0],
                          "levels": [1.0, 1.0, 1.0]}}  # fmt: skip
    obs, info = env.reset(seed=0, options=opts)
    assert info["scenario"]["reference"]["kind"] == "step"
    for _ in range(150):
        obs, _, _, _, info = env.step(np.zeros(3, np.float32))
    phys = obs.astype(np.float64) * ATTITUDE_OBS_SCALES[:25]
    np.testing.assert_allclose(
        phys[ATTITUDE_SLICES["angle_ref"]], info["angle_ref"], rtol=1e-6, atol=1e-9
    )
    # ideal sensors: the measured error is the true one
    np.testing.assert_allclose(
        phys[ATTITUDE_SLICES["angle_error"]], info["angle_error"], rtol=1e-5, atol=1e-8
    )
    a0 = np.radians(2.0)  # ideal conditions: alpha0 = 2 deg
    t = info["t"]
    assert info["angle_ref"][0] == pytest.approx(
        a0 + np.radians(2.0) * (1 - np.exp(-(t - 0.5) / 0.5))
    )


def test_bad_options_raise_and_change_nothing():
    env = HSVCentroidAttitudeEnv()
    env.reset(seed=0)
    before = env.scenario
    for bad in (
        {"reference": {"amplitude": [4.0, 0.0, 0.0]}},
        {"reference": {"amplitude": [0.0, 0.6, 0.0]}},
        {"reference": {"kind": "square"}},
        {"reference": {"times": [3.0, 2.0, 4.0]}},
        {"reference": {"frequency": [0.5, 0.1, 0.1]}},
        {"reference": {"phase": [0.0, 0.0, 0.0]}},
    ):
        with pytest.raises(InvalidInputError):
            env.reset(options=bad)
        assert env.scenario == before
    with pytest.raises(InvalidInputError):
        HSVCentroidAttitudeEnv(task="rate")
    # the rate task refuses an angle reference
    with pytest.raises(InvalidInputError):
        HSVCentroidEnv().reset(options={"reference": {"times": [1.0, 2.0, 3.0]}})


def test_the_rate_task_is_unchanged_beside_it():
    rate = gym.make("HSVCentroid-v0")
    _, info = rate.reset(seed=3)
    assert "angle_error" not in info and set(info["scenario"]["reference"]) == {
        "kind", "amplitude", "frequency", "phase"}  # fmt: skip
    att = gym.make(ID)
    _, ia = att.reset(seed=3)
    # the env generator draws the same episode (shift, conditions, sensors) for the same seed
    for k in ("shift", "initial", "sensors", "episode_seed", "severity"):
        assert ia["scenario"][k] == info["scenario"][k]


def test_metrics_and_faults_and_delay():
    env_kwargs = {"task": "attitude"}
    e = np.radians(np.array([[1.0, 0.5, 4.0], [1.0, 0.5, 4.0]]))
    acts = np.array([[0.1, 0.0, 0.0], [0.1, 0.0, 0.0]])
    m = ev.attitude_episode_metrics(e, acts, np.zeros(3), np.array([0.01, 0.02]), None)
    assert m["angle_rms_after_onset"] == pytest.approx(np.sqrt(1.0 + 4.0 + 1.0))
    assert m["angle_rms_after_onset_beta"] == pytest.approx(0.5)
    assert m["effort"] == pytest.approx(0.01 / 3)
    env = gym.make(ID, fault_weights={"stuck": 1.0}, delay_steps=(2, 2))
    _, info = env.reset(seed=4)
    assert info["scenario"]["fault"]["kind"] == "stuck" and info["scenario"]["delay"] == 2
    eps = []
    for k in range(4):
        _, i = HSVCentroidAttitudeEnv(severity="moderate").reset(seed=800_000 + k)
        eps.append(
            {"id": f"t{k}", "severity": "moderate", "seed": 800_000 + k, "options": i["scenario"]}
        )
    pol = controllers.make("attitude:tsmc_smdo")
    batched = ev.run_batched(pol, eps, env_kwargs)
    single = [ev.run_episode(controllers.make("attitude:tsmc_smdo"), ep, env_kwargs) for ep in eps]
    for b, s in zip(batched, single, strict=True):
        assert b.steps == s.steps and b.metrics == s.metrics
    rows = ev.summarize(batched, "x")
    assert "angle_rms_after_onset_mean" in rows[0] and "angle RMS" in ev.to_markdown(rows)


def test_two_loop_names_and_errors():
    assert set(controllers.TWO_LOOP_NAMES) == {
        f"{law}:{inner}" for law in ("attitude", "attitude_p")
        for inner in ("tsmc", "tsmc_rbf", "tsmc_smdo", "indi")} | {"attitude_p:mpc"}  # fmt: skip
    c = controllers.make("attitude:tsmc", outer_k_alpha=3.0)
    assert c.gains()["outer_k_alpha"] == 3.0
    with pytest.raises(InvalidInputError):
        controllers.make("attitude:tsmc", outer_gamma=2.0)
    with pytest.raises(InvalidInputError):
        controllers.make("attitude:mpc")
    import pickle

    obs, _ = HSVCentroidAttitudeEnv().reset(seed=1)
    c(obs)
    d = pickle.loads(pickle.dumps(c))
    assert np.array_equal(c(obs), d(obs))
    assert hsv_env.registration.ATTITUDE_ENV_ID == ID


def test_attitude_suites_ship_rebuild_and_keep_the_tuning_split_apart():
    from hsv_env import suites

    for name, key, groups in (
        ("attitude", "severity", ("nominal", "mild", "moderate", "severe")),
        ("attitude_faults", "fault", ("none", "effectiveness", "stuck", "rate_limit")),
    ):
        s = ev.load_suite(name)
        assert s["env_id"] == ID and s["episode_steps"] == 2000 and s["group_key"] == key
        for g in groups:
            assert sum(e[key] == g for e in s["episodes"]) == 250
        assert all(e["seed"] < suites.SHIPPED_SEED_MAX for e in s["episodes"])
        assert suites.build(name, 2) == {
            **s,
            "episodes": [e for e in s["episodes"] if int(e["id"][-3:]) < 2],
        }
        assert name in suites.SHIPPED
    faults = ev.load_suite("attitude_faults")["episodes"]
    assert {e["options"]["fault"]["kind"] for e in faults} == {
        "none",
        "effectiveness",
        "stuck",
        "rate_limit",
    }
    assert max(e["options"]["delay"] for e in faults) == 4
    for split in ("attitude_tune", "attitude_faults_tune"):
        spec = suites.SUITES[split]
        assert not spec.shipped and spec.seed(0, 0) >= suites.TUNING_SEED_MIN
    from hsv_env.tuning import tuning, tuning_episodes

    with tuning("test"), pytest.raises(InvalidInputError):
        ev.load_suite("attitude")
    with pytest.raises(InvalidInputError):
        tuning_episodes(1, "attitude")


def test_bench_flies_an_attitude_suite(tmp_path):
    from hsv_env.cli import bench

    suite = ev.select(ev.load_suite("attitude"), per_severity=2)
    path = tmp_path / "s.json"
    import json

    path.write_text(json.dumps(suite))
    doc = tmp_path / "doc.md"
    doc.write_text("x\n<!-- bench-attitude:start -->\n<!-- bench-attitude:end -->\n")
    out = tmp_path / "out"
    rc = bench.main(["--suite", str(path), "--controllers", "attitude:indi", "--out", str(out),
                     "--update-readme", str(doc)])  # fmt: skip
    assert rc == 0
    text = doc.read_text()
    assert "TSMC two-loop (TSM outer) (reference)" in text and "INDI two-loop" in text
    assert "angle_rms_after_onset" in (out / "paired.md").read_text()
    assert (out / "performance_profile.png").stat().st_size > 0


def test_packaged_attitude_policies_are_entries_of_the_attitude_suites_only(tmp_path):
    import json

    from hsv_env import entries
    from hsv_env.cli import bench
    from hsv_env.policies import PACKAGED, metadata

    # a packaged policy trained on the attitude task is an entry of the attitude suites (flown
    # by default), never of the rate task's, and the rate task's learned entries are not flown
    # on the attitude suites
    att = {n for n in PACKAGED
           if metadata(n)["policy"]["policy_config"]["env_kwargs"].get("task") == "attitude"}  # fmt: skip
    assert att and set(entries.ATTITUDE_LEARNED) == att
    assert not att & set(entries.LEARNED) and not att & set(entries.NAMES)
    default = set(entries.ATTITUDE_DEFAULT)
    assert att <= default and not set(entries.LEARNED) & default
    assert not att & set(entries.BASE_FREE)
    suite = ev.select(ev.load_suite("attitude"), per_severity=1)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(suite))
    out = tmp_path / "out"
    name = sorted(att)[0]
    rc = bench.main(["--suite", str(path), "--controllers", name, "--out", str(out)])
    assert rc == 0
    rows = json.loads((out / "results.json").read_text())
    flown = {r["controller"] for r in rows}
    assert {entries.label(name), entries.label("attitude:tsmc")} <= flown, flown
    # a rate-task policy is no entry of an attitude suite: a usage error (exit status 2)
    assert (
        bench.main(["--suite", str(path), "--controllers", "ppo_residual", "--out", str(out)]) == 2
    )


def test_the_planners_fly_the_angle_objective():
    # the oracle on an attitude env plans on its angles (its rollouts track the outer loop's
    # rate command from the true angles), and mpc flies under the proportional outer loop
    env = HSVCentroidAttitudeEnv(conditions="ideal")
    opts = {"reference": {"kind": "step", "amplitude": [1.0, 0.0, 5.0], "times": [0.2, 9.0, 9.0],
                          "levels": [1.0, 1.0, 1.0]}}  # fmt: skip
    for pol in (controllers.Oracle(env), controllers.make("attitude_p:mpc")):
        obs, info = env.reset(seed=0, options=opts)
        pol.reset()
        for _ in range(250):
            obs, _, term, _, info = env.step(pol(obs).astype(np.float32))
            assert not term
        # 2.3 s in: alpha and bank have followed most of their steps (1 and 5 deg)
        e = np.degrees(info["angle_error"])
        assert abs(e[0]) < 0.3 and abs(e[2]) < 1.5, e


def test_vector_infos_carry_the_angle_keys_of_the_single_env():
    venv = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point")
    venv.reset(seed=11)
    single = HSVCentroidAttitudeEnv()
    single.reset(seed=11)
    act = np.tile(np.array([0.0, 0.01, 0.0], np.float32), (2, 1))
    for _ in range(5):
        _, _, _, _, vinfo = venv.step(act)
        _, _, _, _, info = single.step(act[0])
    for key in ("angle_ref", "angle_error"):
        assert np.array_equal(vinfo[key][0], info[key]) and vinfo[f"_{key}"].all()
    assert np.array_equal(vinfo["measured"]["angle_error"][0], info["measured"]["angle_error"])
    rate = gym.make_vec("HSVCentroid-v0", num_envs=2, vectorization_mode="vector_entry_point")
    rate.reset(seed=11)
    assert "angle_error" not in rate.step(act)[4]


def test_attitude_bench_flies_the_planners_by_default_and_fills_the_excess():
    import argparse
    import dataclasses

    from hsv_env import entries
    from hsv_env.cli import bench

    a = argparse.Namespace(controllers=None, reference=entries.REFERENCE, policy=[])
    names, reference, _ = bench._attitude_entries(a)
    assert reference == "attitude:tsmc" and names[0] == reference
    assert {"oracle", "attitude_p:mpc", *entries.ATTITUDE_NAMES, *entries.ATTITUDE_LEARNED} == set(
        names
    )
    # the excess column of every entry is filled when the oracle is among them (its results
    # stand in here: the two-loop entry's, each episode a tenth better)
    from hsv_env import suites

    suite = suites.build("attitude_tune", per_group=2)
    res = {n: ev.run_suite(entries.make(n), suite) for n in ("attitude:tsmc", "attitude:indi")}
    m = bench.ATTITUDE_METRIC
    res["oracle"] = [dataclasses.replace(r, metrics={**r.metrics, m: 0.9 * r.metrics[m]})
                     for r in res["attitude:indi"]]  # fmt: skip
    rows = [ln for ln in bench.attitude_tables(res, reference, False).splitlines()
            if ln.startswith("| INDI two-loop")]  # fmt: skip
    assert len(rows) == 4 and all(not r.rstrip(" |").endswith("–") for r in rows), rows
    without = bench.attitude_tables({k: v for k, v in res.items() if k != "oracle"}, reference,
                                    False)  # fmt: skip
    assert all(ln.rstrip(" |").endswith("–") for ln in without.splitlines()
               if ln.startswith("| INDI two-loop"))  # fmt: skip
