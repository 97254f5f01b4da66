"""Angular-acceleration actions through the nominal inversion (docs/controllers.md,
"Angular-acceleration actions").

A policy in this action space outputs a normalised command a ∈ [−1, 1]³; the commanded body
angular acceleration is ν = a ⊙ ν_max (rad/s², per axis p, q, r; default
``_core.NU_MAX_RAD_S2``), and the action sent to the env is the normalised virtual deflection
clip(G⁻¹ (ν − f) / 20°, −1, 1), with (f, G) the nominal affine rate model of docs/model.md §6.4
at the observation, the model every baseline inverts. The inversion runs in Rust on the whole
batch (``_core.nominal_inversion``, the GIL released); [`NominalInversionAction`][hsv_env.inversion.NominalInversionAction] is the
single-env wrapper, and the training pipeline ([`hsv_env.policies.pipeline.PolicyInputVecEnv`][hsv_env.policies.pipeline.PolicyInputVecEnv])
and [`hsv_env.policies.LearnedPolicy`][hsv_env.policies.LearnedPolicy] apply the same function to their batches.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from . import _core
from .envs import HSVCentroidEnv
from .errors import InvalidInputError, reject_unknown
from .suites import TUNING_SEED_MIN

#: The action spaces of a learned policy: surfaces (``None``, the env's own) or ``"nu"``.
ACTION_SPACES = ("nu",)
#: The keys of an ``action`` section.
ACTION_KEYS = ("space", "nu_max")


def _positive(x: float) -> bool:
    """Whether ``x`` is a finite float > 0 (an integer too large for a float is not)."""
    try:
        return bool(np.isfinite(float(x)) and x > 0)
    except OverflowError:
        return False


def action_config(cfg: Any) -> dict[str, Any] | None:
    """The checked ``action`` section: ``None`` (the env's normalised deflections) or
    ``{"space": "nu", "nu_max": [p, q, r]}`` (rad/s², finite and > 0; default
    ``_core.NU_MAX_RAD_S2``). Unknown keys and bad values raise ``InvalidInputError`` naming
    the key."""
    if cfg is None or cfg == {}:
        return None
    if not isinstance(cfg, dict):
        raise InvalidInputError(f"action: expected a mapping or null, got {cfg!r}")
    reject_unknown(cfg, ACTION_KEYS, "action.")
    space = cfg.get("space", "nu")
    if space not in ACTION_SPACES:
        raise InvalidInputError(f"action.space: {space!r} is not one of {', '.join(ACTION_SPACES)}")
    nu_max = cfg.get("nu_max", list(_core.NU_MAX_RAD_S2))
    if (
        not isinstance(nu_max, list | tuple)
        or len(nu_max) != 3
        or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in nu_max)
        or not all(_positive(x) for x in nu_max)
    ):
        raise InvalidInputError(
            f"action.nu_max: expected 3 finite numbers > 0 (rad/s², p q r), got {nu_max!r:.120}"
        )
    return {"space": space, "nu_max": [float(x) for x in nu_max]}


def _obs(obs: Any) -> np.ndarray:
    a = np.asarray(obs)
    if a.dtype.kind not in "fiu":
        raise InvalidInputError(f"obs: expected real numbers, got dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.float32)


def invert(obs: Any, nu_rad_s2: Any) -> np.ndarray:
    """Normalised actions that realise the angular accelerations ``nu_rad_s2`` (rad/s², shape
    (3,) or (n, 3)) at the observations ``obs`` ((25|28,) or (n, 25|28)):
    clip(G⁻¹ (ν − f) / 20°, −1, 1); a zero action where the nominal model is not finite."""
    o = _obs(obs)
    nu = np.ascontiguousarray(np.asarray(nu_rad_s2, dtype=np.float64))
    single = o.ndim == 1
    if single:
        if nu.shape != (3,):
            raise InvalidInputError(f"nu: expected shape (3,) for one observation, got {nu.shape}")
        return np.asarray(_core.nominal_inversion(o[None, :], nu[None, :]))[0]
    if o.ndim != 2:
        raise InvalidInputError(f"obs: expected shape (dim,) or (n, dim), got {o.shape}")
    return np.asarray(_core.nominal_inversion(o, nu))


def nominal_model(obs: Any) -> tuple[np.ndarray, np.ndarray]:
    """(f (n, 3) rad/s², G (n, 3, 3) rad/s² per rad) of the nominal model at observations
    (n, 25|28), as [`invert`][hsv_env.inversion.invert] and the baselines evaluate it."""
    o = _obs(obs)
    if o.ndim != 2:
        raise InvalidInputError(f"obs: expected shape (n, dim), got {o.shape}")
    f, g = _core.nominal_model_batch(o)
    return np.asarray(f), np.asarray(g)


def nu_action(obs: Any, policy_action: Any, cfg: dict[str, Any]) -> np.ndarray:
    """The env action of a policy in the ``nu`` space: [`invert`][hsv_env.inversion.invert] of
    ν = clip(a, −1, 1) ⊙ ``cfg["nu_max"]``."""
    a = np.clip(np.asarray(policy_action, dtype=np.float64), -1.0, 1.0)
    return invert(obs, a * np.asarray(cfg["nu_max"], dtype=np.float64))


class NominalInversionAction(gym.Wrapper):
    """HSVCentroid-v0 with its action in angular-acceleration space: ``step(a)`` sends
    [`nu_action`][hsv_env.inversion.nu_action] of ``a`` at the latest observation. The action space stays
    Box(−1, 1, (3,)) float32 (a normalised ν); observations, rewards and info are the env's."""

    def __init__(self, env: gym.Env, nu_max: Any = None) -> None:
        super().__init__(env)
        self.cfg = action_config(
            {"space": "nu"} if nu_max is None else {"space": "nu", "nu_max": list(nu_max)}
        )
        self._last: np.ndarray | None = None

    @property
    def nu_max_rad_s2(self) -> np.ndarray:
        """ν_max per axis p, q, r (rad/s²)."""
        assert self.cfg is not None
        return np.asarray(self.cfg["nu_max"])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        obs, info = self.env.reset(seed=seed, options=options)
        self._last = np.asarray(obs)
        return obs, info

    def action(self, action: Any) -> np.ndarray:
        """The env action of the normalised ν ``action`` at the latest observation."""
        if self._last is None:
            raise RuntimeError("NominalInversionAction: reset() before the first step")
        assert self.cfg is not None
        return nu_action(self._last, action, self.cfg)

    def step(self, action: Any) -> Any:
        obs, rew, term, trunc, info = self.env.step(self.action(action))
        self._last = np.asarray(obs)
        return obs, rew, term, trunc, info


#: The inputs and the outputs of the control-sign table, in the order of G's columns and rows.
SIGN_INPUTS: tuple[str, ...] = ("δa", "δe", "δr")
SIGN_OUTPUTS: tuple[str, ...] = ("ṗ", "q̇", "ṙ")


def control_effectiveness(
    conditions: str = "realistic", starts: int = 200, seed_base: int | None = None
) -> np.ndarray:
    """G (starts, 3, 3) of the nominal model (docs/model.md §6.4, rad/s² per rad of [δa, δe,
    δr]) at the trimmed initial states of ``starts`` episodes of ``conditions`` drawn with
    seeds ``seed_base + k`` (default: the tuning seeds, ``hsv_env.suites.TUNING_SEED_MIN``)."""
    base = TUNING_SEED_MIN if seed_base is None else int(seed_base)
    env = HSVCentroidEnv(conditions=conditions)
    obs = np.array([env.reset(seed=base + k)[0] for k in range(int(starts))])
    return nominal_model(obs)[1]


def _sign_cell(g: np.ndarray) -> str:
    if np.all(g == 0.0):
        return "0"
    sign = "+" if np.all(g > 0) else "−" if np.all(g < 0) else "±"
    return (
        f"{sign} ({g.min():.3g} … {g.max():.3g})"
        if g.min() != g.max()
        else f"{sign} ({g.min():.3g})"
    )


def control_sign_table(starts: int = 200) -> str:
    """The markdown table of control signs: which sign of ṗ, q̇, ṙ a positive δa, δe, δr gives,
    with the range of G's entry (rad/s² per rad) over the realistic corridor's trimmed starts
    ([`control_effectiveness`][hsv_env.inversion.control_effectiveness]) and at the paper's point (``ideal``); ``±``: the sign
    changes over the corridor, ``0``: no effect in the model."""
    real = control_effectiveness("realistic", starts)
    ideal = control_effectiveness("ideal", 1)
    rows = ["| positive input | " + " | ".join(SIGN_OUTPUTS) + " |", "|---|---|---|---|"]
    for j, name in enumerate(SIGN_INPUTS):
        cells = [
            f"{_sign_cell(real[:, i, j])}; ideal {_sign_cell(ideal[:, i, j])}" for i in range(3)
        ]
        rows.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"
