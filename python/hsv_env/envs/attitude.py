"""The Gymnasium environment of the attitude task, ``HSVCentroidAttitude-v0`` (docs/attitude.md):
the rate task's env with ``task="attitude"``."""

from __future__ import annotations

from typing import Any

from ..config import ENV_DEFAULTS
from ..errors import InvalidInputError
from ._signature import keyword_signature
from .rate import HSVCentroidEnv


class HSVCentroidAttitudeEnv(HSVCentroidEnv):
    """Aerodynamic-angle tracking of the same vehicle: ``HSVCentroidAttitude-v0`` (docs/attitude.md).

    The task of most hypersonic flight-control papers, one loop out from ``HSVCentroid-v0``:
    track commanded [α_ref, β_ref, μ_ref] for 20 s at 100 Hz (``ATTITUDE_EPISODE_STEPS`` = 2000
    steps) with the vehicle, shifts, conditions, faults, sensors, envelope and action of
    ``HSVCentroid-v0`` (one env core, ``task="attitude"``). References, drawn per episode
    from the episode seed: α_ref = α0 + ΔA_α ρ_α(t), β_ref = ΔA_β ρ_β(t), μ_ref = μ0 + ΔA_μ ρ_μ(t)
    with ρ a ``step`` sequence (one to three steps, each through a first-order filter,
    τ = 0.5 s), a ``sine`` (0.05–0.3 Hz) or ``hold``; |ΔA| ≤ 3°, 0.5°, 20°, α_ref inside
    [−2°, 12°] with a trim at both ends. ``reset(options={"reference": {...}})`` takes
    ``kind``, ``amplitude`` (deg), ``times`` (s), ``levels`` and ``frequency`` (Hz);
    ``info["scenario"]`` replays the episode bit for bit.

    The observation has the rate task's entries, with the angle references, their rates and
    the measured angle errors at 3–11 (``hsv_env.observation.ATTITUDE_OBSERVATION_LAYOUT``).
    ``info`` adds ``angle_ref`` and ``angle_error`` (true, rad; ``info["measured"]`` the
    measured error). The reward's tracking term takes the weighted angle error w ⊙ e (deg,
    w = 1, 4, 0.25 for α, β, μ) in the place of the rate error. ``fault_weights`` and
    ``delay_steps`` turn on faults and delay as on ``HSVCentroid-v0``.
    """

    def __init__(
        self,
        severity: str = ENV_DEFAULTS["severity"],
        *,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        task = kwargs.pop("task", "attitude")
        if task != "attitude":
            raise InvalidInputError(
                f"task: HSVCentroidAttitude-v0 flies the attitude task, got {task!r} "
                "(use HSVCentroid-v0 for body rates)"
            )
        super().__init__(severity, render_mode=render_mode, task="attitude", **kwargs)


HSVCentroidAttitudeEnv.__init__.__signature__ = keyword_signature().replace(  # type: ignore[attr-defined]
    parameters=[
        p.replace(default="attitude") if p.name == "task" else p
        for p in keyword_signature().parameters.values()
    ]
)
