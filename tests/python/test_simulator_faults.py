"""hsv_env.Simulator with an actuator fault and a transport delay (docs/model.md §7.1), in the
form of the env's reset options: the delayed command, a stuck surface, bad input, and the same
bits as an env flown with the same commands."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import hsv_env
from hsv_env import Simulator

#: The surface limit (rad): the env's action times it is the command it sends.
LIMIT = 20.0 * math.pi / 180.0


def commands(n: int) -> list[np.ndarray]:
    """n distinct small commands (rad)."""
    return [
        np.array([0.002 * math.sin(0.3 * k), 0.003 * math.cos(0.2 * k), -0.001 * k / n])
        for k in range(n)
    ]


@pytest.mark.parametrize("d", [1, 3, hsv_env._core.MAX_DELAY_STEPS])
def test_a_delayed_simulator_applies_the_command_of_step_k_minus_d(d: int) -> None:
    sim = Simulator(delay=d)
    plain = Simulator()
    trim = sim.command.copy()
    assert np.array_equal(trim, [0.0, sim.trim_elevator, 0.0])
    # the fill command is the trim's on the grid of normalised actions (within one rounding)
    fill = (trim / LIMIT) * LIMIT
    np.testing.assert_allclose(fill, trim, rtol=1e-15, atol=0.0)
    sent = commands(3 * d + 5)
    for k, u in enumerate(sent):
        sim.step(u)
        want = sent[k - d] if k >= d else fill
        assert np.array_equal(sim.command, want), (k, sim.command, want)
        # the undelayed vehicle flown with the applied commands has the same bits
        plain.step(want)
        assert np.array_equal(sim.state_vector, plain.state_vector), k
    # without delay the applied command is the sent one
    undelayed = Simulator(delay=0)
    undelayed.step(sent[0])
    assert np.array_equal(undelayed.command, sent[0])


def test_a_stuck_rudder_holds_its_surface() -> None:
    stuck = Simulator(fault={"kind": "stuck", "surface": "rudder", "onset": 0.0})
    free = Simulator()
    cmd = np.array([0.0, stuck.trim_elevator, math.radians(5.0)])
    for _ in range(30):
        stuck.step(cmd)
        free.step(cmd)
    assert stuck.state["delta_r"] == 0.0  # held where it was at the onset (offset 0)
    assert free.state["delta_r"] > math.radians(4.0)  # the intact rudder follows
    # an offset moves the stuck surface to it and holds it there
    off = Simulator(fault={"kind": "stuck", "surface": "rudder", "onset": 0.0, "offset": 2.0})
    for _ in range(100):
        off.step(cmd)
    assert abs(off.state["delta_r"] - math.radians(2.0)) < 1e-9


def test_an_effectiveness_fault_past_its_onset_changes_the_flight() -> None:
    faulted = Simulator(fault={"kind": "effectiveness", "surface": "rudder", "onset": 0.05,
                               "effectiveness": 0.3})  # fmt: skip
    free = Simulator()
    cmd = np.array([0.0, free.trim_elevator, math.radians(3.0)])
    for k in range(20):
        faulted.step(cmd)
        free.step(cmd)
        if k < 5:  # steps starting before the onset are intact
            assert np.array_equal(faulted.state_vector, free.state_vector), k
    assert faulted.state["r"] != free.state["r"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"delay": hsv_env._core.MAX_DELAY_STEPS + 1}, "delay"),
        ({"delay": -1}, "delay"),
        ({"delay": 1.5}, "delay"),
        ({"delay": True}, "delay"),
        ({"fault": {"kind": "melted"}}, "fault.kind"),
        ({"fault": {"kind": "stuck", "colour": 1}}, "fault.colour"),
        ({"fault": {"kind": "stuck", "effectiveness": 0.5}}, "fault.effectiveness"),
        ({"fault": {"kind": "effectiveness", "effectiveness": 1.5}}, "fault.effectiveness"),
        ({"fault": {"surface": "rudder"}}, "fault.surface"),
        ({"fault": "stuck"}, "fault"),
    ],
)
def test_bad_fault_or_delay_is_one_clear_error(kwargs: dict, match: str) -> None:
    with pytest.raises(hsv_env.InvalidInputError, match=match) as e:
        Simulator(**kwargs)
    assert "\n" not in str(e.value)


def test_the_config_keeps_the_fault_and_the_delay_and_copies_fly_the_same() -> None:
    import copy
    import pickle

    fault = {"kind": "rate_limit", "surface": "left_elevon", "onset": 0.02, "rate_factor": 0.2}
    sim = Simulator(kappa=0.1, fault=fault, delay=2)
    assert sim.config == {"kappa": 0.1, "fault": fault, "delay": 2}
    for u in commands(7):
        sim.step(u)
    twins = [copy.copy(sim), pickle.loads(pickle.dumps(sim))]
    for u in commands(12):
        for s in [sim, *twins]:
            s.step(u)
    for t in twins:
        assert np.array_equal(t.state_vector, sim.state_vector)
        assert np.array_equal(t.command, sim.command)


@pytest.mark.parametrize(
    "fault",
    [
        None,
        {"kind": "stuck", "surface": "right_elevon", "onset": 0.04, "offset": -1.5},
        {"kind": "rate_limit", "surface": "rudder", "onset": 0.0, "rate_factor": 0.3},
        {"kind": "effectiveness", "surface": "left_elevon", "onset": 0.1, "effectiveness": 0.4},
    ],
)
@pytest.mark.parametrize("delay", [0, 2, 4])
def test_a_simulator_flies_the_bits_of_an_env_with_the_same_fault_and_delay(
    fault: dict | None, delay: int
) -> None:
    env = gym.make("HSVCentroid-v0", conditions="ideal").unwrapped
    options = {
        "initial": {"altitude": 33_000.0, "velocity": 4590.0, "alpha": 2.0, "beta": 0.0,
                    "bank": 0.0},
        "shift": {"profile": "none"},
        "delay": delay,
    }  # fmt: skip
    if fault is not None:
        options["fault"] = fault
    env.reset(seed=5, options=options)
    sim = Simulator(fault=fault, delay=delay)
    rng = np.random.default_rng(1)
    for k in range(40):
        a = rng.uniform(-0.3, 0.3, size=3)
        _, _, _, _, info = env.step(a)
        sim.step(np.clip(a, -1.0, 1.0) * LIMIT)
        s = sim.state
        assert list(info["rate"]) == [s["p"], s["q"], s["r"]], k
        assert list(info["deflection"]) == [s["delta_R"], s["delta_L"], s["delta_r"]], k
        assert info["alpha"] == s["alpha"] and info["beta"] == s["beta"], k
        assert info["altitude"] == s["h"], k
