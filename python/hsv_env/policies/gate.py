"""The error gate of a residual policy: a correction that vanishes at the sensor floor.

A residual policy applies clip(SMC(obs) + g · k · r, −1, 1) ([`hsv_env.policies.pipeline`][hsv_env.policies.pipeline],
item 5), where r is the low-passed residual and g ∈ [0, 1] the gate. Without a gate g = 1. With
one, g is a smooth function of how far the tracking error the policy observes stands above the
floor that gyro noise and bias leave under the base controller:

- m, a first-order low-pass of |e| (the vector norm of the observed rate error, °/s):
  m_k = m_{k−1} + (Δt/τ)(|e_k| − m_{k−1}), m_0 = 0, τ = ``tau`` (s); the low-pass averages the
  gyro noise, so a single noisy sample does not open the gate;
- g = S((m − lo) / (hi − lo)), S(x) = 3x² − 2x³ on [0, 1] (0 below, 1 above): **g = 0 while m ≤
  ``lo``** (°/s, the floor: the base alone flies), **g = 1 once m ≥ ``hi``** (°/s: the residual
  acts with its full authority k), C¹ in between, so the gate never steps the action.

The gate reads the observation only (the rate-error entries the policy already sees), and it is
stateful per episode (m), reset with the residual's filter. Its parameters are part of the
residual config (``residual.gate = {"tau", "lo", "hi"}``), so a policy saved with a gate acts
with it wherever it is loaded.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _core
from ..errors import InvalidInputError

DT = float(_core.CONTROL_PERIOD_S)
#: The keys of a gate config: low-pass time constant (s) and the floor and full-authority error
#: levels (°/s).
GATE_KEYS = ("tau", "lo", "hi")


def _number(key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"{key}: expected a number, got {v!r}")
    f = float(v)
    if not np.isfinite(f):
        raise InvalidInputError(f"{key}: must be finite, got {v!r}")
    return f


def gate_config(cfg: Any) -> dict[str, float] | None:
    """The gate config checked: ``tau`` > 0 (s), 0 ≤ ``lo`` < ``hi`` (°/s); ``None`` for no gate.
    Unknown or missing keys are an error."""
    if cfg is None:
        return None
    if not isinstance(cfg, dict):
        raise InvalidInputError(
            f"residual.gate: expected an object or null, got {type(cfg).__name__}"
        )
    keys = set(cfg)
    if keys != set(GATE_KEYS):
        odd = sorted(keys ^ set(GATE_KEYS))[0]
        raise InvalidInputError(
            f"residual.gate.{odd}: {'unknown' if odd in keys else 'missing'} "
            f"(expected {', '.join(GATE_KEYS)})"
        )
    tau = _number("residual.gate.tau", cfg["tau"])
    lo = _number("residual.gate.lo", cfg["lo"])
    hi = _number("residual.gate.hi", cfg["hi"])
    if tau <= 0.0:
        raise InvalidInputError(f"residual.gate.tau: must be > 0 (s), got {tau}")
    if lo < 0.0:
        raise InvalidInputError(f"residual.gate.lo: must be >= 0 (°/s), got {lo}")
    if hi <= lo:
        raise InvalidInputError(f"residual.gate.hi: must be > lo ({lo} °/s), got {hi}")
    return {"tau": tau, "lo": lo, "hi": hi}


def gate_value(m: Any, lo: float, hi: float) -> np.ndarray:
    """g = S((m − lo)/(hi − lo)) with S(x) = 3x² − 2x³ on [0, 1]: 0 for m ≤ lo, 1 for m ≥ hi."""
    x = np.clip((np.asarray(m, dtype=np.float64) - lo) / (hi - lo), 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


class ErrorGate:
    """The gate of ``n`` parallel episodes: its low-pass state m (°/s) and g."""

    def __init__(self, cfg: dict[str, Any], n: int) -> None:
        c = gate_config(cfg)
        assert c is not None
        self.tau, self.lo, self.hi = c["tau"], c["lo"], c["hi"]
        self.alpha = min(DT / self.tau, 1.0)
        self.m = np.zeros(int(n))

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.m[slice(None) if mask is None else mask] = 0.0

    def update(self, rate_error_deg: np.ndarray) -> np.ndarray:
        """Advances m with the observed rate errors (n, 3) in °/s; returns g (n,)."""
        e = np.linalg.norm(np.asarray(rate_error_deg, dtype=np.float64), axis=1)
        self.m = self.m + self.alpha * (e - self.m)
        return self.value()

    def update_rows(self, rate_error_deg: np.ndarray, idx: np.ndarray) -> None:
        """Advances m of the episodes ``idx`` only, with their observed rate errors (len(idx), 3)."""
        e = np.linalg.norm(np.asarray(rate_error_deg, dtype=np.float64), axis=1)
        self.m[idx] = self.m[idx] + self.alpha * (e - self.m[idx])

    def value(self) -> np.ndarray:
        """g of the current state, (n,)."""
        return gate_value(self.m, self.lo, self.hi)
