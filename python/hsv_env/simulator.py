"""``hsv_env.Simulator``: one vehicle of docs/model.md, advanced one 10 ms control period per call."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from . import _core


class Simulator:
    """A configured vehicle with its state.

    Keyword arguments (all optional): ``kappa`` (shift mass fraction κ ∈ (0, 1], default 0.05),
    ``substeps`` (RK4 sub-steps per 10 ms step, default 2), ``ixz`` (kg·m²), ``thrust`` (N),
    ``shift_profile`` ("none", "step", "ramp", "sine", "random"), ``shift_vector`` ([Δx, Δy, Δz]
    m; |Δx| ≤ 2, |Δy|, |Δz| ≤ 0.5), ``shift_onset`` (s), ``shift_ramp_time`` (s),
    ``shift_frequency`` (Hz), ``aero_scale`` (6 factors on CL, CD, CY, Cl, Cm, Cn),
    ``density_scale`` and ``seed`` (of the random shift profile). Bad values raise
    [`InvalidInputError`][hsv_env.errors.InvalidInputError]. The core's table of these keys, with kind, unit
    and description, is ``hsv_env._core.SIMULATOR_PARAMS["config"]`` (defaults in
    ``SIMULATOR_DEFAULTS``); ``reset``'s ``initial`` keys are under ``"initial"``.

    ``fault`` and ``delay`` take the form of the env's reset options ``options["fault"]`` and
    ``options["delay"]`` (docs/model.md §7.1; nothing is drawn): ``fault`` = {``kind``: none,
    effectiveness, stuck or rate_limit, ``surface``, ``onset`` (s), ``effectiveness``,
    ``offset`` (deg), ``rate_factor``}, a key left out at its default (kind none), and
    ``delay`` the transport delay in whole control steps: the command applied over step k is
    the one sent at step k − d, the trim command of the reset before. ``command`` is the
    applied command.

    The simulator starts trimmed at the default initial condition of docs/model.md §7.
    """

    def __init__(
        self,
        *,
        fault: Mapping[str, Any] | None = None,
        delay: int | None = None,
        **config: Any,
    ) -> None:
        # the core validates every keyword, the fault and the delay
        fault_arg: Any = dict(fault) if isinstance(fault, Mapping) else fault
        self._core = _core.Simulator(config, fault_arg, delay)
        self._config = dict(config)
        if fault is not None:
            self._config["fault"] = fault_arg
        if delay is not None:
            self._config["delay"] = delay

    def __copy__(self) -> Simulator:
        """An independent copy (pickle and deepcopy are exact too)."""
        import copy

        return copy.deepcopy(self)

    @property
    def config(self) -> dict[str, Any]:
        """The keyword arguments this simulator was built with."""
        return dict(self._config)

    def reset(self, initial: Mapping[str, Any] | None = None, trim: bool = True) -> None:
        """Back to t = 0 at ``initial`` (keys ``altitude`` m, ``velocity`` m/s, ``alpha``,
        ``beta``, ``bank``, ``gamma``, ``chi`` rad, ``omega`` [p, q, r] rad/s; missing keys take
        the docs/model.md §7 defaults). With ``trim`` the surfaces start at the trim of the unshifted
        vehicle, otherwise at zero."""
        self._core.reset(None if initial is None else dict(initial), trim)

    def step(self, command: Any) -> None:
        """One 10 ms control step with virtual deflections [δa, δe, δr] in rad (held, copied)."""
        self._core.step(command)

    def run(self, command: Any, steps: int) -> None:
        """``steps`` control steps (at most ``MAX_RUN_STEPS``) with the same command (GIL
        released)."""
        self._core.step_n(command, steps)

    @property
    def time(self) -> float:
        """t (s)."""
        return self._core.time

    @property
    def trim_elevator(self) -> float:
        """Trim elevon δe of the last reset (rad)."""
        return self._core.trim_elevator

    @property
    def command(self) -> np.ndarray:
        """The command applied over the last step (δa, δe, δr) (rad): the sent one after the
        delay line (the trim command at reset)."""
        return self._core.command

    @property
    def state(self) -> dict[str, Any]:
        """Named physical quantities (SI, rad): t, position_n, velocity_b, quaternion, p, q, r,
        p_dot, q_dot, r_dot, delta_R, delta_L, delta_r, V, alpha, beta, mu, gamma, chi, V_dot,
        alpha_dot, beta_dot, h, mach, qbar, shift, inertia_c, envelope_violation."""
        return self._core.state()

    @property
    def state_vector(self) -> np.ndarray:
        """The 16-element state (docs/model.md §1)."""
        return self._core.state_vector()

    def derivative(self) -> np.ndarray:
        """ẋ (16) at the current state with the held command and shift."""
        return self._core.derivative()

    def nominal_model(self) -> tuple[np.ndarray, np.ndarray]:
        """(f, G) with ω̇ ≈ f + G u, u = [δa, δe, δr] rad (docs/model.md §6.4, nominal vehicle)."""
        return self._core.nominal_model()
