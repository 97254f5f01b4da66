"""hsv_env.Simulator against the docs/model.md §9 vectors, bad inputs and determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hsv_env
from hsv_env import HSVError, Simulator


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def test_trim_and_shifted_derivative_vector():
    sim = Simulator(
        shift_profile="step", shift_vector=[0.3, 0.1, 0.05], shift_onset=0.0, kappa=0.05
    )
    assert abs(math.degrees(sim.trim_elevator) + 2.5427) < 5e-5
    d = sim.derivative()
    want_w = [1.3986095558e-1, -4.2717422631e-2, -2.2112902960e-3]
    want_v = [-2.8614938516, 7.6564348676e-3, -4.9441328064]
    for i in range(3):
        assert rel(d[10 + i], want_w[i]) < 1e-6
        assert rel(d[3 + i], want_v[i]) < 1e-6
    ic = np.array(sim.state["inertia_c"])
    want_ic = np.array(
        [[652315.25, -36195, -18097.5], [-36195, 6212782.25, -6032.5], [-18097.5, -6032.5, 6221831]]
    )
    np.testing.assert_allclose(ic, want_ic, rtol=1e-9)


def test_zero_input_vector_at_3s():
    sim = Simulator(shift_profile="step", shift_vector=[0.3, 0.1, 0.05], shift_onset=0.505)
    hold = sim.command
    for _ in range(300):
        sim.step(hold)
    s = sim.state
    want = {
        "p": -1.26189484, "q": 9.60681416e-2, "r": -3.81307230e-1, "alpha": 2.64629843e-2,
        "beta": 1.56039429e-1, "mu": -3.46940786e-1, "V": 4586.40872, "h": 32990.967,
    }  # fmt: skip
    for k, v in want.items():
        assert rel(s[k], v) < 1e-6, (k, s[k], v)
    assert abs(s["t"] - 3.0) < 1e-12
    assert s["envelope_violation"] == "beta_out_of_range"  # β = 8.9° (checked before rates)


def test_run_equals_steps():
    a = Simulator(shift_profile="random", shift_vector=[0.5, 0.1, 0.1], shift_onset=0.2, seed=3)
    b = Simulator(shift_profile="random", shift_vector=[0.5, 0.1, 0.1], shift_onset=0.2, seed=3)
    cmd = a.command
    a.run(cmd, 150)
    for _ in range(150):
        b.step(cmd)
    assert np.array_equal(a.state_vector, b.state_vector)


def test_nominal_model_shapes_and_linearisation():
    sim = Simulator()
    f, g = sim.nominal_model()
    assert f.shape == (3,) and g.shape == (3, 3)
    # At trim with no shift, f + G u0 reproduces the true ω̇ (r = 0, I = J0).
    u0 = sim.command
    np.testing.assert_allclose(f + g @ u0, sim.derivative()[10:13], atol=1e-12)
    assert g[1, 1] > 0  # positive δe pitches nose up (docs/model.md §2)
    assert g[0, 0] > 0  # positive δa rolls right wing down


def test_determinism_bitwise():
    runs = []
    for _ in range(2):
        sim = Simulator(
            shift_profile="random", shift_vector=[0.6, 0.15, 0.15], shift_onset=0.5, seed=11
        )
        cmd = sim.command
        for _ in range(200):
            sim.step(cmd)
        runs.append(sim.state_vector)
    assert np.array_equal(runs[0], runs[1])
    other = Simulator(
        shift_profile="random", shift_vector=[0.6, 0.15, 0.15], shift_onset=0.5, seed=12
    )
    other.run(other.command, 200)
    assert not np.array_equal(other.state_vector, runs[0])


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"shift_vector": [2.1, 0, 0]}, "shift"),
        ({"shift_vector": [0, 0.51, 0]}, "shift"),
        ({"shift_vector": [0, 0, -0.6]}, "shift"),
        ({"kappa": 0.0}, "kappa"),
        ({"kappa": 1.5}, "kappa"),
        ({"substeps": 0}, "substeps"),
        ({"shift_profile": "wobble"}, "shift_profile"),
        ({"shift_vector": [1, 2]}, "shift_vector"),
        ({"warp": 9}, "warp"),
        ({"kappa": "big"}, "kappa"),
    ],
)
def test_bad_config_raises(kwargs, key):
    with pytest.raises(ValueError) as exc:
        Simulator(**kwargs)
    assert isinstance(exc.value, HSVError)
    assert key in str(exc.value)


@pytest.mark.parametrize(
    "command", [[math.nan, 0, 0], [0, math.inf, 0], [0, 0, -math.inf], [0, 0], [[0, 0, 0]]]
)
def test_bad_command_changes_nothing(command):
    sim = Simulator(shift_profile="step", shift_vector=[0.3, 0, 0], shift_onset=0.0)
    sim.run(sim.command, 10)
    before, t = sim.state_vector, sim.time
    with pytest.raises(hsv_env.InvalidInputError):
        sim.step(command)
    assert np.array_equal(before, sim.state_vector) and sim.time == t


def test_bad_reset_changes_nothing():
    sim = Simulator()
    sim.run(sim.command, 5)
    before = sim.state_vector
    for initial in ({"altitude": math.nan}, {"velocity": -5.0}, {"spin": 1.0}, {"omega": [1, 2]}):
        with pytest.raises(ValueError):
            sim.reset(initial)
        assert np.array_equal(before, sim.state_vector)


def test_reset_initial_and_no_trim():
    sim = Simulator()
    sim.reset({"altitude": 40000.0, "velocity": 5000.0, "alpha": math.radians(3)}, trim=True)
    s = sim.state
    assert abs(s["h"] - 40000) < 1e-9 and abs(s["V"] - 5000) < 1e-9
    assert abs(s["q_dot"]) < 1e-10
    sim.reset(trim=False)
    assert sim.state["delta_R"] == 0.0


def test_simulator_keyword_tables_come_from_the_core():
    """The core's tables of the ``config`` and ``initial`` keys are the accepted keys, each with
    its kind, unit, doc and a default that the simulator accepts back."""
    from hsv_env import _core

    params, defaults = _core.SIMULATOR_PARAMS, _core.SIMULATOR_DEFAULTS
    assert set(params) == set(defaults) == {"config", "initial"}
    assert {"kappa", "substeps", "shift_vector", "aero_scale", "seed"} <= set(params["config"])
    assert set(params["initial"]) == {
        "altitude",
        "velocity",
        "alpha",
        "beta",
        "bank",
        "gamma",
        "chi",
        "omega",
    }
    for section in ("config", "initial"):
        assert set(params[section]) == set(defaults[section])
        for kind, unit, doc in params[section].values():
            assert kind and doc and isinstance(unit, str)
    assert defaults["config"]["kappa"] == 0.05 and defaults["config"]["substeps"] == 2
    assert defaults["initial"]["altitude"] == 33_000.0
    # The defaults, given explicitly, build the default simulator bit for bit.
    explicit = Simulator(**defaults["config"])
    explicit.reset(defaults["initial"])
    assert np.array_equal(explicit.state_vector, Simulator().state_vector)
    # An unknown key names the valid ones, in the table's order.
    with pytest.raises(hsv_env.InvalidInputError, match="valid: " + ", ".join(params["config"])):
        Simulator(kapa=0.1)
