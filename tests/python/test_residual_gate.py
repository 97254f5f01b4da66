"""The residual's error gate (hsv_env.policies.gate) and the packaged residual variant."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hsv_env
from hsv_env import controllers, entries
from hsv_env.policies.gate import ErrorGate, gate_config, gate_value
from hsv_env.policies.pipeline import RATE_ERROR, RATE_ERROR_SCALE_DEG, ResidualBase

GATE = {"tau": 0.2, "lo": 0.05, "hi": 0.15}


def test_gate_is_zero_at_the_floor_one_above_and_smooth_between():
    m = np.array([0.0, 0.03, 0.05, 0.1, 0.15, 0.2, 5.0])
    g = gate_value(m, 0.05, 0.15)
    assert np.array_equal(g[:3], np.zeros(3))  # at or below the floor: closed
    assert np.array_equal(g[4:], np.ones(3))  # at or above hi: full authority
    assert g[3] == pytest.approx(0.5)  # S(½) = ½
    x = np.linspace(0.0, 0.3, 3001)
    gx = gate_value(x, 0.05, 0.15)
    assert np.all(np.diff(gx) >= 0)  # monotone
    slope = np.diff(gx) / np.diff(x)
    assert slope[0] == 0 and slope[-1] == 0 and np.max(np.abs(np.diff(slope))) < 0.1  # C¹


def test_gate_low_passes_the_observed_error_norm():
    gate = ErrorGate(GATE, 2)
    e = np.array([[0.03, 0.0, 0.04], [1.0, 0.0, 0.0]])  # |e| = 0.05 and 1 °/s
    for _ in range(300):  # 3 s = 15 τ
        g = gate.update(e)
    assert gate.m == pytest.approx([0.05, 1.0], rel=1e-6)
    assert g[0] == pytest.approx(0.0, abs=1e-9) and g[1] == 1.0
    # one noisy sample does not open a closed gate: a step of 2 °/s moves m by Δt/τ of it
    gate.reset()
    gate.update(np.array([[2.0, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    assert gate.m[0] == pytest.approx(0.1) and gate.value()[1] == 0.0
    gate.reset(np.array([True, False]))
    assert gate.m[0] == 0.0


@pytest.mark.parametrize(
    "cfg, key",
    [
        ({"tau": 0.2, "lo": 0.05}, "residual.gate.hi: missing"),
        ({**GATE, "width": 1}, "residual.gate.width: unknown"),
        ({**GATE, "tau": 0.0}, "residual.gate.tau: must be > 0"),
        ({**GATE, "lo": -0.1}, "residual.gate.lo: must be >= 0"),
        ({**GATE, "hi": 0.05}, "residual.gate.hi: must be > lo"),
        ({**GATE, "lo": "x"}, "residual.gate.lo: expected a number"),
        ({**GATE, "tau": float("nan")}, "residual.gate.tau: must be finite"),
        ([0.2], "residual.gate: expected an object"),
    ],
)
def test_gate_config_names_the_bad_key(cfg, key):
    with pytest.raises(hsv_env.InvalidInputError, match=key):
        gate_config(cfg)


def _obs(n: int, err_deg: float) -> np.ndarray:
    env = hsv_env.HSVCentroidEnv(severity="nominal")
    o, _ = env.reset(seed=1)
    obs = np.repeat(o[None, :], n, axis=0)
    obs[:, RATE_ERROR] = 0.0
    obs[:, RATE_ERROR.start] = err_deg / RATE_ERROR_SCALE_DEG
    return obs


def test_gated_residual_is_its_base_at_the_floor_and_adds_k_r_above():
    res = {"base": "tsmc_smdo", "k": 0.15, "filter": 1.0, "gate": GATE}
    pi = np.full((1, 3), 0.5)
    for err, g in ((0.02, 0.0), (1.0, 1.0)):
        gated = ResidualBase(res, 1, per_env_reset=False)
        plain = controllers.make("tsmc_smdo")
        obs = _obs(1, err)
        for _ in range(200):
            b = gated(obs)
            a = gated.apply(b, pi)
            ref = np.asarray(plain(obs[0]), dtype=np.float64)
        assert np.array_equal(b[0], ref)  # the base acts as the plain controller
        assert np.allclose(a, np.clip(b + g * 0.15 * pi, -1, 1), atol=1e-12)


def test_residual_config_keeps_or_omits_the_gate():
    from hsv_env.policies.pipeline import residual_config

    assert "gate" not in residual_config({"base": "tsmc", "k": 0.1})
    assert residual_config({"base": "tsmc", "gate": GATE})["gate"] == GATE
    with pytest.raises(hsv_env.InvalidInputError, match="residual.gate.hi"):
        residual_config({"base": "tsmc", "gate": {"tau": 1, "lo": 0.1, "hi": 0.1}})


# -- the packaged variant -------------------------------------------------------------------------
def test_variant_entry_is_listed_and_flies_the_shipped_weights_with_its_sidecar():
    from hsv_env.policies import VARIANTS, load, variant

    name = "ppo_residual_small"
    assert name in VARIANTS and name in entries.NAMES and name in entries.LEARNED
    meta = variant(name)
    shipped, small = load(meta["policy"]), load(name)
    ws, wv = shipped.model.state_dict(), small.model.state_dict()
    assert set(ws) == set(wv) and all(np.array_equal(ws[k].numpy(), wv[k].numpy()) for k in ws)
    assert small.residual["k"] == meta["residual"]["k"] != shipped.residual["k"]
    assert small.residual["gains"] == meta["residual"]["gains"]
    # every gain of the base is pinned in the sidecar: a later retune of the preset cannot reach it
    assert set(meta["residual"]["gains"]) == set(controllers.make("tsmc_smdo").gains())
    assert small.config["features"] == shipped.config["features"]


def test_variant_is_deterministic_and_batched_like_single():
    from hsv_env import evaluation as ev
    from hsv_env.suites import build

    pol = entries.make("ppo_residual_small")
    eps = build("tune", 2)["episodes"][::2]
    a = ev.run_batched(pol, eps, steps=150)
    b = ev.run_batched(entries.make("ppo_residual_small"), eps, steps=150)
    one = ev.run_episode(entries.make("ppo_residual_small"), eps[0], steps=150)
    assert [r.metrics for r in a] == [r.metrics for r in b]
    assert one.metrics["rms"] == pytest.approx(a[0].metrics["rms"], rel=1e-6)


def test_variant_sidecar_is_checked(tmp_path, monkeypatch):
    from hsv_env import policies

    bad = {"policy": "ppo_residual", "residual": {"k": 0.02, "filter": 0.5}}
    (tmp_path / "v.json").write_text(json.dumps(bad))
    monkeypatch.setattr(policies, "_files", lambda: tmp_path)
    monkeypatch.setitem(policies.VARIANTS, "v", "v")
    with pytest.raises(hsv_env.InvalidInputError, match="residual.filter: unknown key"):
        policies.variant("v")
    (tmp_path / "v.json").write_text(json.dumps({"policy": "nope", "residual": {}}))
    with pytest.raises(hsv_env.InvalidInputError, match="policy: 'nope'"):
        policies.variant("v")


def test_bench_lists_the_variant_by_default_and_flies_it(tmp_path):
    from hsv_env.cli import bench

    assert "ppo_residual_small" in bench.ALL_CONTROLLERS
    out = tmp_path / "b"
    rc = bench.main(["--controllers", "ppo_residual_small", "tsmc_smdo", "--reference", "tsmc_smdo",
                     "--episodes", "1", "--out", str(out)])  # fmt: skip
    assert rc == 0
    rows = json.loads((out / "paired.json").read_text())
    rows = rows["rows"] if isinstance(rows, dict) else rows
    assert {r["entry"] for r in rows} == {"ppo_residual_small", "tsmc_smdo"}
    assert "PPO residual (small authority)" in (out / "paired.md").read_text()
