"""The sliding-mode baselines through Python: interface, shift blindness, batching, closed loop."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import hsv_env
from hsv_env import controllers
from hsv_env import evaluation as ev
from hsv_env.observation import OBS_DIM, OBS_DIM_PRIVILEGED


@pytest.mark.parametrize("name, cls", [("tsmc", controllers.TSMC), ("tsmc_rbf", controllers.TSMCRBF),
                                       ("tsmc_rbf_fixed", controllers.TSMCRBFFixed),
                                       ("tsmc_smdo", controllers.TSMCSMDO), ("indi", controllers.INDI)])  # fmt: skip
def test_make_and_classes(name, cls):
    c = controllers.make(name)
    assert isinstance(c, cls) and c.name == name
    g = c.gains()
    assert g and all(np.isfinite(v) for v in g.values())
    key = next(iter(g))
    c2 = controllers.make(name, **{key: g[key] * 0.9})
    assert c2.gains()[key] == pytest.approx(g[key] * 0.9)


def test_names_come_from_the_core():
    assert controllers.NAMES == tuple(hsv_env._core.CONTROLLER_NAMES)
    assert {"tsmc", "tsmc_rbf", "tsmc_rbf_fixed", "tsmc_smdo", "indi"} <= set(controllers.NAMES)


@pytest.mark.parametrize("name", controllers.NAMES)
def test_pickle_and_deepcopy_round_trip_mid_flight(name):
    """A pickled or deep-copied controller (single and batched) continues bit for bit."""
    import copy
    import pickle

    seq = _obs_sequence(80)[:, :OBS_DIM]
    c, b = controllers.make(name), controllers.make(name).batched(2)
    for o in seq[:40]:
        c(o)
        b(np.stack([o, o]))
    clones = [pickle.loads(pickle.dumps(c)), copy.deepcopy(c)]
    bclones = [pickle.loads(pickle.dumps(b._core)), copy.deepcopy(b._core)]
    for o in seq[40:]:
        want, bwant = c(o), b(np.stack([o, o]))
        for k in clones:
            assert np.array_equal(k(o), want)
        for k in bclones:
            assert np.array_equal(k.act(np.stack([o, o])), bwant)
    assert clones[0].gains() == c.gains()


def test_indi_presets_and_gains():
    real, ideal = controllers.make("indi"), controllers.make("indi", preset="ideal")
    assert real.gains()["omega_n"] == 40.0 and ideal.gains()["omega_n"] == 150.0
    assert real.gains()["k_p"] == 70.0 and ideal.gains()["k_p"] == 120.0
    assert controllers.make("indi", k_q=12.5).gains()["k_q"] == 12.5
    with pytest.raises(ValueError, match="omega_n"):
        controllers.make("indi", omega_n=-1.0)


def test_bad_names_and_gains():
    with pytest.raises(ValueError):
        controllers.make("pid")
    with pytest.raises(hsv_env.HSVError):
        controllers.make("tsmc", not_a_gain=1.0)
    with pytest.raises(ValueError):
        controllers.TSMC(k1_p=float("nan"))
    c = controllers.make("tsmc")
    with pytest.raises(ValueError):
        c(np.zeros(7, np.float32))


def test_outputs_bounded_for_random_observations():
    rng = np.random.default_rng(0)
    for name in controllers.NAMES:
        c = controllers.make(name)
        for _ in range(2000):
            obs = rng.uniform(-10, 10, OBS_DIM).astype(np.float32)
            a = c(obs)
            assert a.shape == (3,) and np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0)


def _obs_sequence(n: int = 300) -> np.ndarray:
    env = hsv_env.HSVCentroidEnv(severity="severe", observe_shift=True)
    obs, _ = env.reset(seed=5, options={"shift": {"profile": "step", "onset": 0.5}})
    seq = [obs]
    pol = controllers.make("tsmc")
    for _ in range(n - 1):
        obs, *_ = env.step(pol(obs[:OBS_DIM]))
        seq.append(obs)
    return np.array(seq)


def test_actions_do_not_depend_on_the_true_shift():
    seq = _obs_sequence()
    other = seq.copy()
    other[:, 25:28] = np.random.default_rng(1).uniform(-1, 1, (len(seq), 3))
    for name in controllers.NAMES:
        a, b, c = controllers.make(name), controllers.make(name), controllers.make(name)
        for o1, o2 in zip(seq, other, strict=True):
            x, y, z = a(o1), b(o2), c(o1[:OBS_DIM])
            assert np.array_equal(x, y) and np.array_equal(x, z)


def test_batched_equals_single():
    seq = _obs_sequence(120)[:, :OBS_DIM]
    for name in controllers.NAMES:
        singles = [controllers.make(name) for _ in range(3)]
        batch = controllers.make(name).batched(3)
        for k in range(len(seq) - 2):
            rows = seq[k : k + 3]
            out = batch(rows)
            want = np.stack([s(r) for s, r in zip(singles, rows, strict=True)])
            assert np.array_equal(out, want)
        assert len(batch) == 3
    with pytest.raises(ValueError):
        batch(np.zeros((2, OBS_DIM), np.float32))
    assert OBS_DIM_PRIVILEGED == 28


@pytest.mark.parametrize(
    ("suite_name", "preset", "bound"), [("ideal", "ideal", 0.5), ("public", "realistic", 1.0)]
)
def test_closed_loop_regression_on_public_episodes(suite_name, preset, bound):
    # bounds in deg/s; measured worst: ideal < 0.25, realistic 0.53 (a square reference at the
    # thin-air end of the corridor)
    suite = ev.select(ev.load_suite(suite_name), ["nominal", "moderate", "severe"], per_severity=3)
    for name in controllers.NAMES:
        res = ev.run_suite(controllers.make(name, preset=preset), suite, batched=True)
        assert all(r.success for r in res), name
        worst = max(r.metrics["rms"] for r in res)
        assert worst < bound, (name, worst)
        single = ev.run_suite(
            controllers.make(name, preset=preset), ev.select(suite, ["moderate"], 1), batched=False
        )
        batched = [r for r in res if r.id == single[0].id][0]
        assert single[0].metrics == pytest.approx(batched.metrics, rel=1e-12, abs=1e-12)


def test_trim_hold_fails_under_shift():
    suite = ev.select(ev.load_suite("public"), ["severe"], per_severity=3)
    res = ev.run_suite(ev.TrimHold(), suite, batched=True)
    assert not all(r.success for r in res)


def test_compare_cli(tmp_path):
    png = tmp_path / "compare_paper.png"
    r = subprocess.run([sys.executable, "-m", "hsv_env.compare", "--scenario", "paper", "--out", str(tmp_path)],
                       capture_output=True, text=True, check=True)  # fmt: skip
    assert "TSMC+SMDO" in r.stdout and png.stat().st_size > 20_000
    assert png.with_suffix(".csv").exists()


def test_presets_realistic_default_and_ideal() -> None:
    from hsv_env import InvalidInputError, controllers

    for name in ("tsmc", "tsmc_rbf_fixed", "tsmc_smdo"):
        real = controllers.make(name)
        ideal = controllers.make(name, preset="ideal")
        assert real.preset == "realistic" and ideal.preset == "ideal"
        assert real.gains()["gamma"] == 0.9 and ideal.gains()["gamma"] == 0.8
        assert ideal.gains()["tau_rate"] == 0.0 and ideal.gains()["tau_air"] == 0.0
        # the batched copies keep the preset
        assert real.batched(2).preset == "realistic"
        # an explicit gain overrides the preset
        assert controllers.make(name, gamma=0.7).gains()["gamma"] == 0.7
    assert controllers.make("tsmc_smdo").gains()["eps0"] == 0.0084
    assert controllers.make("tsmc_smdo", preset="ideal").gains()["eps0"] == 0.0013
    with pytest.raises(InvalidInputError, match="preset"):
        controllers.make("tsmc", preset="paper")
