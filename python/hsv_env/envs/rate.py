"""The single Gymnasium environment of the rate task, ``HSVCentroid-v0`` (and
``HSVCentroidFaults-v0``, the same class with the fault keywords of ``hsv_env.registration``)."""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import _core
from ..config import ENV_DEFAULTS, arguments_doc
from ..errors import InvalidInputError
from ..observation import OBS_BOUND
from ..render import render_history
from ._signature import keyword_signature

#: The render history keeps at most this many info dicts (the last ones: ten default episodes).
#: Nothing else is kept per step.
RENDER_HISTORY_LIMIT: int = 10 * _core.MAX_EPISODE_STEPS


class HSVCentroidEnv(gym.Env):
    """Body-rate tracking of a hypersonic vehicle whose centre of mass shifts unseen.

    ## Description
    The NASA winged-cone vehicle glides at Mach 15 and 33 km (docs/model.md). During the episode its
    centre of mass moves away from the design point by up to 1 m (severity-dependent) with a
    step, ramp, sine or random profile the agent never observes. The agent must track commanded
    body rates [p, q, r] for 10 s at 100 Hz (docs/benchmark.md §1). The physics (6-DOF rigid body about
    a point that is not the centre of mass, USSA-76, hypersonic coefficient fits, first-order
    actuators, RK4) runs in Rust.

    ## Action Space
    ``Box(-1, 1, (3,), float32)``: virtual deflections [δa, δe, δr] / 20°, mixed into right and
    left elevons δR = δe + δa, δL = δe − δa and rudder δr, each limited to ±20° and driven through
    τ = 0.02 s actuators with a 100 °/s rate limit. Finite values outside [-1, 1] are clipped; a
    NaN, an inf or a wrong shape raises [`InvalidInputError`][hsv_env.errors.InvalidInputError] and changes
    nothing.

    ## Observation Space
    ``Box(-10, 10, (25,), float32)`` (28 with ``observe_shift=True``): rates, references and their
    derivatives, rate errors, α, β, μ, V, h, Mach, q̄, actual deflections and the previous action,
    each divided by a fixed scale (see [`hsv_env.observation`][hsv_env.observation] for the table and
    [`hsv_env.decode_observation`][hsv_env.decode_observation] for the inverse). In the envelope every entry is within ±1.
    The observation is built from the **measured** state of the sensor model
    (docs/benchmark.md §2): noise and a per-episode gyro bias on p, q, r, noise on α, β, μ, V and
    h; Mach and q̄ from the measured V and h through the nominal atmosphere; rate errors =
    measured rate − reference; surfaces exact. ``info`` reports the TRUE values (``rate``,
    ``rate_error``, ``alpha``, ``beta``, ``mu``, ``mach``, ``altitude``, ``airspeed``, ``qbar``)
    and, under ``info["measured"]``, the measured ones (same keys but ``rate_ref``); the reward,
    the metrics and the envelope use the true state. ``obs_noise`` (scaled units, default 0)
    adds noise on top, per entry.

    ## Rewards
    Dense, in [1 − w_t − w_e − w_v − w_x, 1]: ``1 − w_t·tracking − w_e·effort − w_v·variation
    − w_x·[left the envelope]`` with tracking = mean over axes of ½ min(|e|/5, 1) + ½ (1 −
    exp(−(e/0.5)²)) (e in °/s), effort = mean a², variation = mean |a − a_prev| / 2. Defaults
    (w_t, w_e, w_v, w_x) = (1, 0.05, 0.2, 50); override with ``reward_weights``. The signed terms
    are in ``info["reward_terms"]``.

    ## Starting State
    Drawn from the condition set (``conditions``, docs/benchmark.md §2; a name, or a dict of
    custom ranges and sensor levels with altitude weights: docs/env.md "Custom training
    distributions"; [`set_conditions`][hsv_env.envs.HSVCentroidEnv.set_conditions] changes it for later resets). ``"realistic"`` (the
    default): h0 ~ U[26, 42] km, Mach ~ U[11, 18] with V0 = M·a(h0) (USSA-76), α0 ~ U[0, 4]°,
    β0 = 0, μ0 ~ U[−5, 5]°, each of the six aerodynamic coefficient groups × U[0.9, 1.1],
    density × U[0.9, 1.1], gyro noise σ 0.02 °/s with a bias U[−0.01, 0.01] °/s per axis, α, β,
    μ noise σ 0.05°, V 1 m/s, h 5 m. ``"ideal"`` (the paper's point): h = 33 km, V = 4590 m/s,
    α = 2°, β = μ = 0, exact model, perfect sensors. γ = χ = 0, ω = 0, surfaces at the trim of
    the unshifted vehicle at the drawn condition (true aerodynamics). The scenario (shift,
    reference, conditions, initial condition, uncertainty, sensors) is drawn unless given in
    ``reset(options=...)``; ``info["scenario"]`` holds every drawn value, and
    ``reset(options=info["scenario"])`` replays the episode bit for bit (sensor noise included:
    it comes from the episode seed). Units of ``options["sensors"]``: ``rate_noise`` and
    ``rate_bias`` (3 values) in deg/s, ``angle_noise`` in deg, ``airspeed_noise`` in m/s,
    ``altitude_noise`` in m.

    Actuator faults and transport delay (docs/model.md §7.1): off by default (no value is drawn
    for them from the env generator, so the episodes are those of benchmark version 2); the
    keywords ``fault_weights`` and ``delay_steps`` turn them on, and ``HSVCentroidFaults-v0`` is
    this env with docs/benchmark.md §3.2's distribution. ``options["fault"]`` = {``kind``: none,
    effectiveness, stuck or rate_limit, ``surface``: right_elevon, left_elevon or rudder,
    ``onset`` (s), ``effectiveness`` (λ), ``offset`` (deg), ``rate_factor`` (ρ)} and
    ``options["delay"]`` (whole control steps; the trim command flies until the first action
    arrives) are drawn unless given and replay from ``info["scenario"]``. ``info["fault"]``
    reports the kind, the surface and whether the fault acts; ``info["deflection"]`` the true
    surface positions (a stuck surface shows there and in the observation).

    ``info="minimal"`` keeps only ``termination_reason`` (when terminated) in a step's info, for
    throughput; ``reset``'s info stays full.

    ## Episode End
    ``terminated`` when the vehicle leaves the envelope of docs/model.md §8 (α ∉ [−4°, 12°], |β| > 5°,
    a rate > 30 °/s, h ∉ [20, 60] km, M ∉ [4, 24], non-finite state); ``info["termination_reason"]``
    says which. ``truncated`` at ``MAX_EPISODE_STEPS`` = 1000 steps (10 s) through ``gym.make``'s
    TimeLimit, or at ``max_episode_steps`` (at most ``MAX_EPISODE_STEPS_LIMIT`` = 10⁷) when given
    to the class directly. Every frequency, time and size has a finite bound (see the option
    docs); the single env keeps no per-step history except the render history (at most
    ``RENDER_HISTORY_LIMIT`` steps, with a ``render_mode``).

    ## Arguments
    Every keyword is optional; the kinds, units, defaults and ranges are the core's
    (``hsv_env.config.ENV_DEFAULTS``), listed below. ``render_mode`` is ``"rgb_array"``,
    ``"human"`` or ``None`` (default).

    ## Version History
    * v0 (benchmark v4 of the faults): an ``effectiveness`` fault scales the surface's
      increments from their undeflected value (docs/model.md §7.1; λ = 1 and episodes without
      such a fault unchanged, value for value); ``HSVCentroidFaults-v0`` draws every kind
      (25 % each, a stuck fault on an elevon), λ U[0.3, 0.8] and delays of 0…4 steps
      (docs/benchmark.md §3.2).
    * v0 (benchmark v3): actuator faults and transport delay, off by default (the episodes of
      v2 are unchanged): keywords ``fault_weights`` and ``delay_steps``, reset options ``fault``
      and ``delay``, ``info["fault"]``; ``HSVCentroidFaults-v0`` registered.
    * v0 (benchmark v2): the default conditions changed. ``conditions="realistic"`` is the new
      default (flight corridor, aerodynamic and density error, sensor model; the observation is
      built from the measured state, ``info["measured"]`` added, ``info`` gains ``airspeed`` and
      ``qbar``); ``conditions="ideal"`` reproduces the earlier behaviour. ``randomize_initial``
      is retired (the condition set draws the initial condition); ``aero_uncertainty`` and
      ``density_uncertainty`` became overrides of the set's model error (default ``None``: the
      set's). New reset options ``conditions`` and ``sensors``.
    * v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        severity: str = ENV_DEFAULTS["severity"],
        *,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidInputError(
                f"render_mode: {render_mode!r} is not one of human, rgb_array, None"
            )
        kwargs = {"severity": severity, **kwargs}
        self._core = _core.Env(kwargs, 0)  # the core validates every keyword
        if render_mode is not None and kwargs.get("info", ENV_DEFAULTS["info"]) != "full":
            raise InvalidInputError(
                "info: rendering draws the full info of every step; use info='full' with a render_mode"
            )
        self._kwargs = kwargs
        self.render_mode = render_mode
        dim = self._core.obs_dim
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (dim,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self._history: list[dict[str, Any]] = []
        self._reset_done = False
        self._figure: Any = None
        self._closed = False

    # -- Gymnasium API ------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        self._check_open()
        if seed is not None:
            seed = int(_core.check_seed(seed))  # numpy integers too; checked before the core resets
        obs, info = self._core.reset(seed, options)
        super().reset(seed=seed)
        self._reset_done = True
        if self.render_mode is not None:
            self._history = [info]
        return obs, info

    def _check_open(self) -> None:
        if self._closed:
            raise gym.error.ClosedEnvironmentError(
                "HSVCentroid-v0: the env is closed; make a new one"
            )

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._check_open()
        obs, reward, terminated, truncated, info = self._core.step(action)  # copied by the core
        if self.render_mode is not None:
            self._history.append(info)
            if len(self._history) > RENDER_HISTORY_LIMIT:
                del self._history[: len(self._history) - RENDER_HISTORY_LIMIT]
            if self.render_mode == "human":
                self.render()
        return obs, reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode")
            return None
        if self.render_mode == "rgb_array":
            return render_history(self._history)
        self._figure = render_history(self._history, figure=self._figure, show=True)
        return None

    def close(self) -> None:
        """Closes the render window; the env then refuses ``reset`` and ``step``."""
        self._closed = True
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None

    # -- extras ---------------------------------------------------------------------------
    @property
    def scenario(self) -> dict[str, Any]:
        """The resolved scenario of the current episode (nested options)."""
        return self._core.scenario()

    def set_conditions(self, conditions: str | dict[str, Any]) -> None:
        """Sets the condition set of the later resets whose options name none: a name or a
        custom dict, as the ``conditions`` keyword (docs/env.md "Custom training
        distributions"). The current episode and the generator are unchanged; a bad value
        raises [`InvalidInputError`][hsv_env.errors.InvalidInputError] and changes nothing.
        ``reset(options={"conditions": ...})`` sets it for one episode instead."""
        self._core.set_conditions(conditions)
        self._kwargs["conditions"] = self._core.conditions()

    @property
    def conditions(self) -> str | dict[str, Any]:
        """The condition set of the later resets (a name, or the custom dict)."""
        return self._core.conditions()

    def nominal_model(self) -> tuple[np.ndarray, np.ndarray]:
        """(f, G) of docs/model.md §6.4 at the true current state (for analysis, not for policies)."""
        return self._core.nominal_model()

    def truth(self) -> np.ndarray:
        """The truth of the plant for the coming step, (``TRUTH_DIM``,) float64 in the order of
        ``_core.TRUTH_FIELDS`` (true shift, I_C, model-error factors, mass, thrust, and each surface's fault effectiveness and stuck flag): the one
        accessor of the oracle (docs/benchmark.md §4), for analysis, never for policies."""
        return self._core.truth()

    # -- pickling and copies: the core's exact state (bytes), the render history -----------
    def __getstate__(self) -> dict[str, Any]:
        return {
            "kwargs": self._kwargs,
            "render_mode": self.render_mode,
            "core": self._core,  # pickled by the core: generators, simulator, counters, exactly
            "history": self._history,
            "reset_done": self._reset_done,
            "np_random_state": None
            if self._np_random is None
            else self._np_random.bit_generator.state,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        HSVCentroidEnv.__init__(self, render_mode=state["render_mode"], **state["kwargs"])
        core = state["core"]
        if not isinstance(core, _core.Env) or core.obs_dim != self._core.obs_dim:
            raise InvalidInputError(
                "state: the pickled core does not match the pickled keywords (observation length)"
            )
        if not self._core.same_config(core):
            raise InvalidInputError(
                "state: the pickled core does not match the pickled keywords (its configuration: "
                "severity, weights, reward, limits or another keyword)"
            )
        self._core = core
        self._history = list(state["history"])
        self._reset_done = state["reset_done"]
        if state["np_random_state"] is not None:
            self._np_random = np.random.Generator(np.random.PCG64())
            self._np_random.bit_generator.state = state["np_random_state"]

    def __copy__(self) -> HSVCentroidEnv:
        return copy.deepcopy(self)


HSVCentroidEnv.__init__.__signature__ = keyword_signature()  # type: ignore[attr-defined]
HSVCentroidEnv.__doc__ = (HSVCentroidEnv.__doc__ or "").replace(
    "    ## Version History", arguments_doc() + "\n\n    ## Version History"
)
