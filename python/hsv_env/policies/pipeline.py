"""What stands between the env's observation and a learned policy's network, in one place.

A learned controller of HSVCentroid-v0 is a pipeline, used identically in training
([`PolicyInputVecEnv`][hsv_env.policies.pipeline.PolicyInputVecEnv], an SB3 ``VecEnvWrapper``) and at evaluation
([`hsv_env.policies.LearnedPolicy`][hsv_env.policies.LearnedPolicy]):

1. **features** ([`ObsFeatures`][hsv_env.policies.pipeline.ObsFeatures]), computed from the env's 25-entry observation only (the
   env's observation contract is unchanged; entries 25–27 of a privileged observation are
   dropped, so a learned policy is as blind to the shift as the sliding-mode controllers):

   - ``fine_error``: tanh(e / s) per axis, e the observed rate error in °/s and s
     ``fine_error_scale`` (°/s, default 0.1). The observation scales e by 10 °/s, so the errors
     that matter (0.01–0.1 °/s) are 1e-3 of its range; this entry resolves them.
   - ``integral``: a leaky integral of e, z_k = z_{k−1} + Δt (e_k − z_{k−1}/τ), in °/s·s divided
     by ``integral_scale`` (°·s/s, default 0.1) and clipped to ±10; τ = ``integral_tau`` (s,
     default 2). It is the integral action a flight-control engineer gives a controller; the leak
     bounds it (|z| ≤ τ max|e|).
   - ``base_action``: for a residual policy, the base controller's action (normalised), so π sees
     what it corrects.
   - ``privileged`` (**the critic's only**, an asymmetric actor-critic): the true shift (the
     privileged observation's entries 25–27, so the training env needs ``observe_shift=True``)
     and tanh(e_true / s) of the TRUE rate error (the env's record, not the gyros), s as
     ``fine_error_scale``. Training fills them; [`LearnedPolicy`][hsv_env.policies.LearnedPolicy] fills
     zeros, and the actor of `AsymmetricActorCriticPolicy`
     multiplies them by zero, so the acting policy never sees them.

2. **frame history** (``frame_stack`` k: the last k feature vectors, oldest first, zeros before
   the first, as SB3's ``VecFrameStack``),
3. **normalisation** (VecNormalize's running mean/variance of training, frozen, and its clip),
4. the network, and
5. **residual composition** (``residual = {"base": "tsmc" | "tsmc_smdo", "k": k, "filter": β,
   "gains": {...}}``): the applied action is clip(SMC(obs) + k·r, −1, 1), the base running on the
   same observation with the gains pinned at training time (so a later retune of the defaults does
   not change a trained policy), and r the residual through a first-order low-pass,
   r_k = r_{k−1} + β (π_k − r_{k−1}) (β = 1: no filter). With a filter, ``base_action`` features
   also carry r_{k−1}, so the policy's input stays Markov. An optional ``"gate": {"tau", "lo",
   "hi"}`` scales the correction by g ∈ [0, 1], a smooth function of the low-passed observed
   rate error (`hsv_env.policies.gate`): clip(SMC(obs) + g·k·r, −1, 1).

The *policy config* (``policy_config`` in every saved model's sidecar) holds items 1, 2 and 5 plus
the training env kwargs, so a saved model always carries what it needs to act.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from hsv_env.inversion import action_config, nu_action

from .. import _core, controllers
from ..errors import InvalidInputError
from ..observation import OBS_BOUND, OBS_DIM, OBSERVATION_LAYOUT, SLICES
from .gate import ErrorGate, gate_config

DT = float(_core.CONTROL_PERIOD_S)
#: the rate errors inside an observation and their scale (10 °/s per unit), from the core's layout
RATE_ERROR = SLICES["rate_error"]
RATE_ERROR_SCALE_RAD = float(
    next(g for g in OBSERVATION_LAYOUT if g["name"] == "rate_error")["scale"][0]
)
RATE_ERROR_SCALE_DEG = float(np.degrees(RATE_ERROR_SCALE_RAD))
#: the true shift inside a privileged observation (entries 25–27)
SHIFT = SLICES["shift"]

FEATURE_DEFAULTS: dict[str, Any] = {
    "fine_error": False,
    "fine_error_scale": 0.1,
    "integral": False,
    "integral_tau": 2.0,
    "integral_scale": 0.1,
    "base_action": False,
    "privileged": False,
}
#: width of the critic-only ``privileged`` block (true shift, true fine rate error); it is the
#: last block of a feature vector
PRIVILEGED_DIM = 6
#: the attitude task's two-loop controllers (docs/attitude.md) are bases too, but the planner's
RESIDUAL_BASES = ("tsmc", "tsmc_smdo", *_core.TWO_LOOP_NAMES[:-1])


def _positive(key: str, v: Any) -> float:
    """``v`` if it is a finite real number > 0 (not a bool or str), else ``InvalidInputError``."""
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"{key}: expected a number > 0, got {v!r}")
    f = float(v)
    if not (np.isfinite(f) and f > 0.0):
        raise InvalidInputError(f"{key}: must be a finite number > 0, got {v!r}")
    return f


def feature_config(cfg: dict[str, Any] | None) -> dict[str, Any]:
    """The full feature config (defaults filled in), checked: the switches are bools, the scales
    and τ finite numbers > 0; unknown keys are an error."""
    if cfg is not None and not isinstance(cfg, dict):
        raise InvalidInputError(f"features: expected an object, got {type(cfg).__name__}")
    cfg = dict(cfg or {})
    unknown = set(cfg) - set(FEATURE_DEFAULTS)
    if unknown:
        raise InvalidInputError(
            f"features: unknown keys {sorted(unknown)}; known: {sorted(FEATURE_DEFAULTS)}"
        )
    out = {**FEATURE_DEFAULTS, **cfg}
    for k, default in FEATURE_DEFAULTS.items():
        if isinstance(default, bool):
            if not isinstance(out[k], bool):
                raise InvalidInputError(f"features.{k}: expected true or false, got {out[k]!r}")
        else:
            out[k] = _positive(f"features.{k}", out[k])
    return out


def residual_config(cfg: dict[str, Any] | None, pin_gains: bool = False) -> dict[str, Any] | None:
    """The full residual config; ``pin_gains`` fills in the base's current default gains."""
    if not cfg:
        return None
    if not isinstance(cfg, dict):
        raise InvalidInputError(f"residual: expected an object or null, got {type(cfg).__name__}")
    unknown = set(cfg) - {"base", "k", "filter", "gains", "preset", "gate"}
    if unknown:
        raise InvalidInputError(
            f"residual: unknown keys {sorted(unknown)} (known: base, k, filter, gains, preset, gate)"
        )
    base = cfg.get("base")
    if not isinstance(base, str) or base not in RESIDUAL_BASES:
        raise InvalidInputError(
            f"residual.base: {base!r} is not one of {', '.join(RESIDUAL_BASES)}"
        )
    k = _positive("residual.k", cfg.get("k", 0.15))
    if not 0.0 < k <= 2.0:
        raise InvalidInputError(f"residual.k: must be in (0, 2], got {k}")
    beta = _positive("residual.filter", cfg.get("filter", 1.0))
    if not 0.0 < beta <= 1.0:
        raise InvalidInputError(f"residual.filter: must be in (0, 1], got {beta}")
    gains = cfg.get("gains")
    if gains is not None and (
        not isinstance(gains, dict) or not all(isinstance(g, str) for g in gains)
    ):
        raise InvalidInputError("residual.gains: expected an object of gain name -> number")
    if "preset" in cfg and cfg["preset"] not in controllers.PRESETS:
        raise InvalidInputError(
            f"residual.preset: {cfg['preset']!r} is not one of {', '.join(controllers.PRESETS)}"
        )
    # a policy saved before gain presets existed pinned the then-defaults, which are the "ideal" preset
    preset = cfg.get("preset", controllers.DEFAULT_PRESET if gains is None else "ideal")
    if gains is None and pin_gains:
        gains = controllers.make(base, preset=preset).gains()
    out = {"base": base, "k": k, "filter": beta, "preset": preset,
           "gains": None if gains is None else dict(gains)}  # fmt: skip
    gate = gate_config(cfg.get("gate"))
    if gate is not None:
        out["gate"] = gate
    return out


class ObsFeatures:
    """Feature vectors of ``n`` parallel episodes (stateful: the leaky integrals)."""

    def __init__(self, cfg: dict[str, Any] | None, n: int, filtered: bool = False) -> None:
        self.cfg = feature_config(cfg)
        self.n = int(n)
        self.z = np.zeros((self.n, 3))
        width = {"fine_error": 3, "integral": 3, "base_action": 6 if filtered else 3,
                 "privileged": PRIVILEGED_DIM}  # fmt: skip
        self.dim = OBS_DIM + sum(w for k, w in width.items() if self.cfg[k])

    def reset(self, mask: np.ndarray | None = None) -> None:
        if mask is None:
            self.z[:] = 0.0
        else:
            self.z[mask] = 0.0

    def actor_mask(self, frame_stack: int = 1) -> np.ndarray:
        """1 for every entry of a (stacked) feature vector the actor may see, 0 for the
        critic-only ``privileged`` block of each frame."""
        keep = np.ones(self.dim, np.float32)
        if self.cfg["privileged"]:
            keep[-PRIVILEGED_DIM:] = 0.0
        return np.tile(keep, int(frame_stack))

    def privileged_block(self, obs: np.ndarray, true_rate_error: np.ndarray) -> np.ndarray:
        """The critic-only block of privileged observations ``obs`` (n, 28) and true rate errors
        (n, 3, rad/s)."""
        o = np.asarray(obs, dtype=np.float32)
        if o.shape[1] < SHIFT.stop:
            raise ValueError(
                "features.privileged needs the privileged observation (env observe_shift=True)"
            )
        e = np.degrees(np.asarray(true_rate_error, dtype=np.float64))
        fine = np.tanh(e / float(self.cfg["fine_error_scale"]))
        return np.concatenate([o[:, SHIFT], fine.astype(np.float32)], axis=1)

    def __call__(
        self,
        obs: np.ndarray,
        base_action: np.ndarray | None = None,
        advance: bool = True,
        privileged: np.ndarray | None = None,
    ) -> np.ndarray:
        """Features of obs (n, ≥25); ``advance=False`` computes without updating the integrals.
        ``privileged`` is the critic-only block ([`privileged_block`][hsv_env.policies.pipeline.ObsFeatures.privileged_block]); zeros when absent."""
        o = np.asarray(obs, dtype=np.float32)[:, :OBS_DIM]
        parts = [o]
        e = o[:, RATE_ERROR].astype(np.float64) * RATE_ERROR_SCALE_DEG
        c = self.cfg
        if c["fine_error"]:
            parts.append(np.tanh(e / float(c["fine_error_scale"])).astype(np.float32))
        if c["integral"]:
            z = self.z + DT * (e - self.z / float(c["integral_tau"]))
            if advance:
                self.z = z
            parts.append(
                np.clip(z / float(c["integral_scale"]), -OBS_BOUND, OBS_BOUND).astype(np.float32)
            )
        if c["base_action"]:
            if base_action is None:
                raise ValueError("features.base_action needs a residual base controller")
            parts.append(np.asarray(base_action, dtype=np.float32))
        if c["privileged"]:
            parts.append(
                np.zeros((o.shape[0], PRIVILEGED_DIM), np.float32)
                if privileged is None
                else np.asarray(privileged, dtype=np.float32)
            )
        return np.concatenate(parts, axis=1)

    def space(self) -> spaces.Box:
        return spaces.Box(-OBS_BOUND, OBS_BOUND, (self.dim,), np.float32)


class ResidualBase:
    """The base sliding-mode controllers of ``n`` episodes, resettable one by one (training) or
    together (evaluation, batched in Rust), and the low-pass state r of the residual."""

    def __init__(self, residual: dict[str, Any], n: int, per_env_reset: bool) -> None:
        name, gains = residual["base"], residual.get("gains") or {}
        preset = residual.get("preset", controllers.DEFAULT_PRESET)
        self.name = name
        self.k = float(residual["k"])
        self.beta = float(residual.get("filter", 1.0))
        self.filtered = self.beta < 1.0
        self.n = int(n)
        self.r = np.zeros((self.n, 3))
        gate = residual.get("gate")
        #: the error gate (`hsv_env.policies.gate`), or ``None`` (g = 1)
        self.gate = ErrorGate(gate, self.n) if gate is not None else None
        if per_env_reset:
            self._singles = [controllers.make(name, preset=preset, **gains) for _ in range(self.n)]
            self._batch = None
        else:
            self._singles = []
            one = controllers.make(name, preset=preset, **gains)
            self._batch = one.batched(self.n) if self.n > 1 else one

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.r[slice(None) if mask is None else mask] = 0.0
        if self.gate is not None:
            self.gate.reset(mask)
        if self._batch is not None:
            self._batch.reset()
            return
        idx = range(self.n) if mask is None else np.flatnonzero(mask)
        for i in idx:
            self._singles[i].reset()

    def features(self, base_action: np.ndarray) -> np.ndarray:
        """What ``base_action`` features carry: the base action (and r_{k−1} with a filter)."""
        return np.concatenate([base_action, self.r], axis=1) if self.filtered else base_action

    def apply(self, base_action: np.ndarray, policy_action: np.ndarray) -> np.ndarray:
        """clip(base + g·k·r) with r ← r + β(clip(π) − r); advances the filter. g is the error
        gate's value for the observation the base last acted on (1 without a gate)."""
        pi = np.clip(np.asarray(policy_action, dtype=np.float64), -1.0, 1.0)
        self.r = self.r + self.beta * (pi - self.r)
        if self.gate is None:
            return np.clip(base_action + self.k * self.r, -1.0, 1.0)
        g = self.gate.value()[:, None]
        return np.clip(base_action + g * (self.k * self.r), -1.0, 1.0)

    def _observe(self, o: np.ndarray, idx: np.ndarray | None = None) -> None:
        """Advances the gate with the rate errors of observations ``o`` (rows ``idx`` only)."""
        if self.gate is None:
            return
        e = o[:, RATE_ERROR].astype(np.float64) * RATE_ERROR_SCALE_DEG
        if idx is None:
            self.gate.update(e)
        else:
            self.gate.update_rows(e[idx], idx)

    def rows(self, obs: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Actions of the per-env controllers ``idx`` only (the others do not advance)."""
        o = np.ascontiguousarray(np.asarray(obs, dtype=np.float32)[:, :OBS_DIM])
        self._observe(o, idx)
        return np.stack([self._singles[i](o[i]) for i in idx])

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        o = np.ascontiguousarray(np.asarray(obs, dtype=np.float32)[:, :OBS_DIM])
        self._observe(o)
        if self._batch is None:
            return np.stack([c(x) for c, x in zip(self._singles, o, strict=True)])
        if self.n == 1:
            return np.asarray(self._batch(o[0]), dtype=np.float64)[None, :]
        return np.asarray(self._batch(o), dtype=np.float64)


def compose(
    base: np.ndarray | None, policy_action: np.ndarray, residual: dict[str, Any] | None
) -> np.ndarray:
    """The applied action of an unfiltered pipeline: clip(π) or clip(base + k·clip(π))."""
    a = np.clip(np.asarray(policy_action, dtype=np.float64), -1.0, 1.0)
    if residual is None:
        return a
    return np.clip(base + residual["k"] * a, -1.0, 1.0)


try:  # the training wrapper needs SB3 (the `train` extra); the rest of this module does not
    from stable_baselines3.common.vec_env import VecEnvWrapper
except ImportError:  # pragma: no cover - exercised only without SB3
    VecEnvWrapper = object  # type: ignore[misc,assignment]


class PolicyInputVecEnv(VecEnvWrapper):
    """Training side of the pipeline: features (and the residual base) inside the VecEnv.

    The agent's action is π's output; the wrapper applies [`compose`][hsv_env.policies.pipeline.compose] (or, with an
    ``action`` section, the nominal inversion of [`hsv_env.inversion.nu_action`][hsv_env.inversion.nu_action] at the
    current observations, on the whole batch) and adds to the env's
    reward a penalty on π alone: ``- size · mean(π²) - rate · mean((π_k − π_{k−1})²)``, so a
    residual that does not improve tracking is pushed back to zero and cannot chatter.
    ``terminal_observation`` is mapped into feature space before the state is reset.
    """

    def __init__(
        self,
        venv: Any,
        features: dict[str, Any] | None = None,
        residual: dict[str, Any] | None = None,
        penalty: dict[str, float] | None = None,
        action: dict[str, Any] | None = None,
    ) -> None:
        self.residual = residual_config(residual, pin_gains=True)
        self.action = action_config(action)
        if self.action is not None and self.residual is not None:
            raise ValueError("action: an angular-acceleration action takes no residual base")
        feats = feature_config(features)
        n = venv.num_envs
        filtered = self.residual is not None and self.residual["filter"] < 1.0
        self.features = ObsFeatures(feats, n, filtered)
        super().__init__(
            venv, observation_space=self.features.space(), action_space=venv.action_space
        )
        self.base = ResidualBase(self.residual, n, per_env_reset=True) if self.residual else None
        pen = dict(penalty or {})
        self.size_w = float(pen.pop("size", 0.0))
        self.rate_w = float(pen.pop("rate", 0.0))
        if pen:
            raise ValueError(f"penalty: unknown keys {sorted(pen)} (known: size, rate)")
        self._hsv_venv: Any = venv  # hsv_env's VecEnv: the source of the true rate errors
        self._raw: np.ndarray | None = None
        self._base_a: np.ndarray | None = None
        self._prev_pi = np.zeros((n, 3))

    def _base_action(self) -> np.ndarray:
        """The residual base's action of the current step (set by every reset and step)."""
        if self._base_a is None:
            raise RuntimeError("PolicyInputVecEnv: reset() before the first step")
        return self._base_a

    @staticmethod
    def _box(obs: Any) -> np.ndarray:
        """The wrapped env's observation batch, one array (hsv_env's Box observation)."""
        if not isinstance(obs, np.ndarray):
            raise TypeError(f"PolicyInputVecEnv: expected an array observation, got {type(obs)}")
        return obs

    def _feat(self, raw: np.ndarray, true_err: np.ndarray | None = None) -> np.ndarray:
        b = self.base.features(self._base_action()) if self.base is not None else None
        return self.features(raw, b, privileged=self._privileged(raw, true_err))

    def _privileged(self, raw: np.ndarray, true_err: np.ndarray | None) -> np.ndarray | None:
        """The critic-only block, from the privileged observation and the env's true rate
        errors (``true_err``; ``None``: those of the env's current record)."""
        if not self.features.cfg["privileged"]:
            return None
        if true_err is None:
            true_err = self._hsv_venv.true_rate_errors()
        return self.features.privileged_block(raw, true_err)

    def reset(self) -> np.ndarray:
        raw = self._box(self.venv.reset())
        self.features.reset()
        self._prev_pi[:] = 0.0
        self._raw = raw
        if self.base is not None:
            self.base.reset()
            self._base_a = self.base(raw)
        return self._feat(raw)

    def step_async(self, actions: np.ndarray) -> None:
        pi = np.clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0)
        self._pi = pi
        applied = self.base.apply(self._base_action(), pi) if self.base is not None else pi
        if self.action is not None:
            if self._raw is None:
                raise RuntimeError("PolicyInputVecEnv: reset() before the first step")
            applied = nu_action(self._raw, pi, self.action)
        self.venv.step_async(applied)

    def step_wait(self) -> Any:
        obs, rew, done, infos = self.venv.step_wait()
        raw = self._box(obs)
        pi = self._pi
        pen = self.size_w * np.mean(pi**2, axis=1) + self.rate_w * np.mean(
            (pi - self._prev_pi) ** 2, axis=1
        )
        rew = rew - pen.astype(rew.dtype)
        self._prev_pi = pi.copy()
        if self.base is not None:
            base_next = self.base(raw)  # advances every base; done rows are recomputed below
        # the true rate errors of the step's record: for a done row, of its final step
        true_err = self._hsv_venv.true_rate_errors() if self.features.cfg["privileged"] else None
        for i in np.flatnonzero(done):
            term = infos[i].get("terminal_observation")
            if term is not None:
                one = ObsFeatures(
                    self.features.cfg, 1, self.base is not None and self.base.filtered
                )
                one.z = self.features.z[i : i + 1].copy()
                b = None
                if self.base is not None:
                    b = base_next[i : i + 1]
                    if self.base.filtered:
                        b = np.concatenate([b, self.base.r[i : i + 1]], axis=1)
                priv = None
                if true_err is not None:
                    priv = one.privileged_block(term[None, :], true_err[i : i + 1])
                infos[i]["terminal_observation"] = one(term[None, :], b, privileged=priv)[0]
        if done.any():
            self.features.reset(done)
            self._prev_pi[done] = 0.0
            if self.base is not None:
                self.base.reset(done)
                idx = np.flatnonzero(done)
                base_next[idx] = self.base.rows(raw, idx)
        if self.base is not None:
            self._base_a = base_next
        self._raw = raw
        if true_err is not None and done.any():
            # a row just reset starts a new episode, whose true error the record (of the final
            # step) does not hold: its measured error stands in for this one step
            true_err = true_err.copy()
            true_err[done] = raw[done][:, RATE_ERROR].astype(np.float64) * RATE_ERROR_SCALE_RAD
        return self._feat(raw, true_err), rew, done, infos
