"""Benchmark v2 (docs/benchmark.md §2–§4): the packaged suites, their generator, the bench's
--suite/--env-kwargs/--preset and the statistics columns."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import hsv_env
from hsv_env import evaluation as ev
from hsv_env import suites
from hsv_env.cli import suites as suites_cmd


def test_packaged_suites_write_out_every_drawn_quantity():
    for name, cond in (("public", "realistic"), ("ideal", "ideal")):
        s = ev.load_suite(name)
        assert s["conditions"] == cond
        for sev in ("nominal", "mild", "moderate", "severe"):
            assert sum(e["severity"] == sev for e in s["episodes"]) >= 25
        for e in s["episodes"]:
            o = e["options"]
            assert o["conditions"] == cond
            assert set(o) >= {"severity", "conditions", "shift", "reference", "initial",
                              "uncertainty", "sensors", "episode_seed"}  # fmt: skip
            assert set(o["sensors"]) == {"rate_noise", "rate_bias", "angle_noise",
                                         "airspeed_noise", "altitude_noise"}  # fmt: skip
            assert set(o["initial"]) == {"altitude", "velocity", "alpha", "beta", "bank"}
    real = ev.load_suite("public")["episodes"]
    h = np.array([e["options"]["initial"]["altitude"] for e in real])
    assert h.min() >= 26_000 and h.max() <= 42_000 and h.std() > 3000
    assert any(e["options"]["sensors"]["rate_bias"] != [0.0, 0.0, 0.0] for e in real)
    ideal = ev.load_suite("ideal")["episodes"]
    assert all(e["options"]["initial"]["altitude"] == 33_000.0 for e in ideal)
    assert all(e["options"]["sensors"]["rate_noise"] == 0.0 for e in ideal)


def test_generator_rebuilds_the_packaged_suites_and_guards_them(tmp_path):
    # the shipped sizes of docs/benchmark.md §3.3, and the generator rebuilds them exactly
    for name, per in (("public", 250), ("ideal", 100)):
        s = ev.load_suite(name)
        assert suites.SUITES[name].per_group == per
        for sev in ("nominal", "mild", "moderate", "severe"):
            assert sum(e["severity"] == sev for e in s["episodes"]) == per
        assert suites.build(name, 2) == {
            **s,
            "episodes": [e for e in s["episodes"] if int(e["id"][-3:]) < 2],
        }
    tail = [e for e in ev.load_suite("public")["episodes"] if e["id"] == "severe-249"]
    assert suites.build("public")["episodes"][-1] == tail[0]
    # the default --out is outside the package; writing into it needs --force
    r = subprocess.run([sys.executable, "-m", "hsv_env.suites.generate", "--per-severity", "1",
                        "--out", str(suites.PACKAGE_DIR)], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and "--force" in r.stderr
    assert suites_cmd.DEFAULT_OUT.resolve().parent != suites.PACKAGE_DIR
    out = tmp_path / "s"
    r = subprocess.run([sys.executable, "-m", "hsv_env.suites.generate", "--suite", "ideal",
                        "--per-severity", "1", "--out", str(out)], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "ideal.json").read_text())["conditions"] == "ideal"


def test_replay_a_realistic_suite_episode_with_sensors_bit_for_bit():
    ep = ev.load_suite("public")["episodes"][70]
    env = hsv_env.HSVCentroidEnv()
    obs1, info1 = env.reset(options=ep["options"])
    assert info1["scenario"] == ep["options"]
    rng = np.random.default_rng(3)
    acts = rng.uniform(-0.05, 0.05, (120, 3)) + obs1[22:25]
    run1 = [env.step(a)[0] for a in acts]
    meas1 = env.step(acts[-1])[4]["measured"]
    env2 = hsv_env.HSVCentroidEnv(conditions="ideal", severity="nominal")
    obs2, _ = env2.reset(seed=99, options=ep["options"])
    assert np.array_equal(obs1, obs2)
    for a, o in zip(acts, run1, strict=True):
        assert np.array_equal(env2.step(a)[0], o)
    meas2 = env2.step(acts[-1])[4]["measured"]
    for k, v in meas1.items():
        assert np.array_equal(v, meas2[k]), k


def test_bench_ideal_suite_with_env_kwargs_and_statistics(tmp_path):
    out = tmp_path / "out"
    r = subprocess.run(
        [sys.executable, "-m", "hsv_env.bench", "--suite", "ideal", "--episodes", "2",
         "--controllers", "tsmc", "tsmc_smdo", "--env-kwargs", '{"observe_shift": true}',
         "--out", str(out)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "ideal conditions" in r.stdout and "`ideal` preset" in r.stdout
    assert "RMS after onset: mean [95 % CI]" in r.stdout
    rows = json.loads((out / "results.json").read_text())
    for row in rows:
        for k in ("rms_after_onset_mean", "rms_after_onset_mean_ci_low", "rms_after_onset_iqm",
                  "rms_after_onset_iqm_ci_high", "rms_after_onset_p95",
                  "peak_error_after_onset_q_mean"):  # fmt: skip
            assert k in row, k
        assert row["rms_after_onset_mean_ci_low"] <= row["rms_after_onset_mean"]
        assert row["rms_after_onset_mean"] <= row["rms_after_onset_mean_ci_high"]
    bad = subprocess.run([sys.executable, "-m", "hsv_env.bench", "--env-kwargs", "[1]",
                          "--out", str(out)], capture_output=True, text=True)  # fmt: skip
    assert bad.returncode == 2 and "--env-kwargs" in bad.stderr


@pytest.mark.parametrize("name", ["tsmc", "tsmc_smdo"])
def test_info_metrics_use_the_true_state(name):
    # the suite metrics come from info["rate_error"] (true); the measured error differs by the
    # sensor noise and bias
    ep = ev.load_suite("public")["episodes"][60]
    env = hsv_env.HSVCentroidEnv()
    obs, info = env.reset(options=ep["options"])
    ctrl = hsv_env.controllers.make(name)
    diffs = []
    for _ in range(50):
        obs, _, _, _, info = env.step(ctrl(obs))
        diffs.append(np.asarray(info["measured"]["rate_error"]) - info["rate_error"])
    d = np.degrees(np.array(diffs))
    bias = np.array(ep["options"]["sensors"]["rate_bias"])
    assert np.allclose(d.mean(axis=0), bias, atol=4 * 0.02 / np.sqrt(50))
    assert 0.01 < d.std(axis=0).mean() < 0.03
