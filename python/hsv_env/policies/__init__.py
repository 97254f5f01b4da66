"""Learned policies of HSVCentroid-v0: the shipped ones, and loading any saved training run.

``hsv_env.policies.load(name_or_path)`` returns a deterministic [`LearnedPolicy`][hsv_env.policies.LearnedPolicy] with the
controllers' interface: ``reset()`` and ``__call__(obs) -> action`` (normalised, shape (3,) or
(n, 3) for a batch), plus ``batched(n)``. It accepts

- a packaged name: ``"ppo"`` (the default, file stem ``ppo_hsvcentroid_v0``),
  ``"ppo_residual"`` or ``"ppo_residual_faults"`` (the residual trained on the faults env); each ships as ``<stem>.pth`` (the policy's weights, tensors only) and
  ``<stem>.json`` (training metadata with a ``"policy"`` entry: algorithm, model architecture,
  policy config and observation normalisation);
- a packaged variant (`VARIANTS`, ``"ppo_residual_small"``): a packaged policy's weights
  flown with residual settings of its own (authority, base gains, error gate), from a small
  sidecar;
- a training run directory (``python -m hsv_env.train --out DIR``): its ``best_model.zip``;
- any model ``.zip`` a training run saved (``final_model.zip``, ``best_model.zip``,
  ``checkpoints/*.zip``), whose sidecar ``<stem>.policy.json`` carries the same ``"policy"``
  entry.

A model without its policy entry (frame history, features, residual base, normalisation) cannot
act as it was trained, so loading one is an error, never a silent fallback. The pipeline from
observation to action is [`hsv_env.policies.pipeline`][hsv_env.policies.pipeline]. Loading needs torch (the weights
are torch's files), the torch reference stable-baselines3 too: the ``train`` (or ``test``) extra.

Loading executes nothing from the files: the weights are read with ``torch.load(...,
weights_only=True)``, checked against the sidecar's architecture, and the actor is evaluated in
the crate's own arithmetic ([`hsv_env.policies.weights`][hsv_env.policies.weights], ``src/policy_net.rs``: the same
actions on every CPU); SB3's own ``load``, which unpickles parts of the zip, is never called
(docs/security.md). ``load(..., reference=True)`` acts through SB3's torch network instead.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from hsv_env.inversion import action_config, nu_action

from .. import _core
from ..errors import InvalidInputError, reject_unknown
from ..files import read_json
from . import weights
from .pipeline import ObsFeatures, ResidualBase, _positive, compose, feature_config, residual_config
from .weights import ALGORITHMS, check_model_spec, model_spec

#: packaged policy name -> file stem in this package
PACKAGED: dict[str, str] = {
    "ppo": "ppo_hsvcentroid_v0",
    "ppo_residual": "ppo_residual",
    "ppo_residual_faults": "ppo_residual_faults",
    "student": "student",
    "attitude_residual": "attitude_residual",
    "attitude_student": "attitude_student",
}
#: packaged variants: name -> the stem of a sidecar ``<stem>.json`` in this package that flies a
#: packaged policy's weights with its residual settings overridden (``{"policy": NAME,
#: "residual": {...}}``: the authority ``k``, the base's pinned ``gains``, the error gate of
#: `hsv_env.policies.gate`)
VARIANTS: dict[str, str] = {"ppo_residual_small": "ppo_residual_small"}
#: the residual keys a variant may override
VARIANT_KEYS = ("k", "gate", "gains")
POLICY_NAME = PACKAGED["ppo"]
SIDECAR_SUFFIX = ".policy.json"
RUN_DIR_MODEL = "best_model.zip"


def policy_entry(
    algorithm: str, policy_config: dict[str, Any], vecnorm: Any | None, model: Any | None = None
) -> dict[str, Any]:
    """The ``"policy"`` entry saved beside every model: what acting needs besides the weights
    (with ``model``, the SB3 model, its architecture: [`hsv_env.policies.weights.model_spec`][hsv_env.policies.weights.model_spec])."""
    norm = None
    if vecnorm is not None and getattr(vecnorm, "norm_obs", True):
        norm = {
            "mean": np.asarray(vecnorm.obs_rms.mean).tolist(),
            "var": np.asarray(vecnorm.obs_rms.var).tolist(),
            "clip_obs": float(vecnorm.clip_obs),
            "epsilon": float(vecnorm.epsilon),
        }
    entry = {"algorithm": algorithm.upper(), "policy_config": policy_config, "obs_norm": norm}
    if model is not None:
        entry["model"] = model_spec(model)
    return entry


ENTRY_KEYS = ("algorithm", "policy_config", "obs_norm", "model")
POLICY_CONFIG_KEYS = ("frame_stack", "features", "residual", "env_kwargs", "action")
OBS_NORM_KEYS = ("mean", "var", "clip_obs", "epsilon")


def _finite_vector(key: str, v: Any) -> np.ndarray:
    if (
        not isinstance(v, list)
        or not v
        or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
    ):
        raise InvalidInputError(f"{key}: expected a non-empty list of numbers")
    a = np.asarray(v, dtype=np.float64)
    if not np.isfinite(a).all():
        raise InvalidInputError(f"{key}: every entry must be finite")
    return a


def check_obs_norm(norm: Any) -> dict[str, Any] | None:
    """The ``obs_norm`` entry checked: ``mean`` and ``var`` lists of one length (finite, var ≥
    0), ``clip_obs`` and ``epsilon`` finite numbers > 0; ``None`` for no normalisation."""
    if norm is None:
        return None
    if not isinstance(norm, dict):
        raise InvalidInputError(f"obs_norm: expected an object or null, got {type(norm).__name__}")
    keys = set(norm)
    if keys != set(OBS_NORM_KEYS):
        odd = sorted(keys ^ set(OBS_NORM_KEYS))[0]
        raise InvalidInputError(f"obs_norm.{odd}: {'unknown' if odd in keys else 'missing'} "
                                f"(expected {', '.join(OBS_NORM_KEYS)})")  # fmt: skip
    mean = _finite_vector("obs_norm.mean", norm["mean"])
    var = _finite_vector("obs_norm.var", norm["var"])
    if var.shape != mean.shape:
        raise InvalidInputError(f"obs_norm.var: has {var.size} entries, mean {mean.size}")
    if (var < 0).any():
        raise InvalidInputError("obs_norm.var: entries must be >= 0")
    out = {"mean": norm["mean"], "var": norm["var"],
           "clip_obs": _positive("obs_norm.clip_obs", norm["clip_obs"]),
           "epsilon": _positive("obs_norm.epsilon", norm["epsilon"])}  # fmt: skip
    big = float(np.finfo(np.float32).max)
    for key in ("mean", "var", "clip_obs", "epsilon"):
        v = np.abs(np.asarray(out[key], dtype=np.float64))
        if (v > big).any():
            at = int(np.argmax(v > big)) if v.ndim else None
            where = "" if at is None else f" at index {at}"
            raise InvalidInputError(
                f"obs_norm.{key}: must fit float32 (|x| <= {big:.4g}), got "
                f"{np.ravel(out[key])[at or 0]}{where}"
            )
    std = norm_std(out)
    if not (np.isfinite(std).all() and (std > 0).all()):
        k = int(np.argmax(~(np.isfinite(std) & (std > 0))))
        raise InvalidInputError(
            f"obs_norm: the float32 sqrt(var + epsilon) must be finite and > 0, got {std[k]} at "
            f"index {k}"
        )
    return out


def norm_std(norm: dict[str, Any]) -> np.ndarray:
    """The float32 standard deviations sqrt(var + epsilon) the observations are divided by."""
    with np.errstate(over="ignore", invalid="ignore"):
        return np.sqrt(np.asarray(norm["var"], dtype=np.float32) + float(norm["epsilon"]))


def check_policy_config(cfg: Any) -> dict[str, Any]:
    """The ``policy_config`` entry checked (``frame_stack``, ``features``, ``residual``,
    ``env_kwargs``); unknown keys are an error."""
    if cfg is None:
        cfg = {}
    if not isinstance(cfg, dict):
        raise InvalidInputError(f"policy_config: expected an object, got {type(cfg).__name__}")
    reject_unknown(cfg, POLICY_CONFIG_KEYS, "policy_config.")
    out = dict(cfg)
    out["frame_stack"] = int(
        _core.check_int(
            "policy_config.frame_stack", cfg.get("frame_stack", 1), 1, _core.MAX_HISTORY
        )
    )
    feature_config(cfg.get("features"))
    residual_config(cfg.get("residual"))
    if action_config(cfg.get("action")) is not None and cfg.get("residual"):
        raise InvalidInputError(
            "policy_config.action: an angular-acceleration action takes no residual"
        )
    kw = cfg.get("env_kwargs")
    if kw is not None and (not isinstance(kw, dict) or not all(isinstance(k, str) for k in kw)):
        raise InvalidInputError("policy_config.env_kwargs: expected an object of keyword -> value")
    return out


def check_entry(entry: Any, source: Any = "policy") -> dict[str, Any]:
    """A sidecar's ``"policy"`` entry checked field by field; an error names the field and
    ``source``."""
    try:
        if not isinstance(entry, dict):
            raise InvalidInputError(f"expected an object, got {type(entry).__name__}")
        reject_unknown(entry, ENTRY_KEYS)
        algo = entry.get("algorithm", "PPO")
        if not isinstance(algo, str) or algo.upper() not in ALGORITHMS:
            raise InvalidInputError(f"algorithm: {algo!r} is not one of {', '.join(ALGORITHMS)}")
        out = {"algorithm": algo.upper(), "policy_config": check_policy_config(entry.get("policy_config")),
               "obs_norm": check_obs_norm(entry.get("obs_norm"))}  # fmt: skip
        if entry.get("model") is not None:
            out["model"] = check_model_spec(entry["model"], algo.upper())
        return out
    except InvalidInputError as e:
        raise InvalidInputError(f"{source}: {e}") from None


def _read_json(path: Path) -> Any:
    """A JSON file's value, or a one-line ``InvalidInputError`` (unreadable, malformed, nested
    too deeply)."""
    return read_json(path, "sidecar")  # a regular file, bounded (hsv_env.files)


class LearnedPolicy:
    """A trained SB3 model as a deterministic controller on raw observations.

    ``policy_config`` keys: ``frame_stack`` (int, default 1), ``features`` (see
    `hsv_env.policies.pipeline.FEATURE_DEFAULTS`), ``residual`` (``None`` or
    ``{"base", "k"}``), ``action`` (``None`` or ``{"space": "nu", "nu_max"}``: the output is a
    normalised angular acceleration flown through the nominal inversion,
    [`hsv_env.inversion`][hsv_env.inversion]), ``env_kwargs`` (the training env's, for the record and for
    ``hsv_env.evaluation``). Stateful per episode (history, integrals, residual base): ``reset()``
    starts an episode; ``batched(n)`` gives n independent episodes on (n, dim) observations.
    """

    def __init__(
        self,
        model: Any,
        policy_config: dict[str, Any] | None = None,
        obs_norm: dict[str, Any] | None = None,
        n: int | None = None,
        algorithm: str = "PPO",
    ) -> None:
        self.model = model
        self.algorithm = algorithm
        self.config = dict(check_policy_config(policy_config))
        obs_norm = check_obs_norm(obs_norm)
        self.frame_stack = self.config["frame_stack"]
        self.features_cfg = feature_config(self.config.get("features"))
        self.residual = residual_config(self.config.get("residual"))
        self.action = action_config(self.config.get("action"))
        self.obs_norm = obs_norm
        if obs_norm is not None:
            self.mean = np.asarray(obs_norm["mean"], dtype=np.float32)
            self.std = norm_std(obs_norm)
            self.clip_obs = float(obs_norm["clip_obs"])
        self.n = n
        self.stateless = False
        self._state: tuple[int, ObsFeatures, ResidualBase | None] | None = None
        self._history: np.ndarray | None = None
        filtered = self.residual is not None and self.residual["filter"] < 1.0
        self._filtered = filtered
        expected = ObsFeatures(self.features_cfg, 1, filtered).dim * self.frame_stack
        shape = getattr(getattr(model, "observation_space", None), "shape", None)
        if shape is not None and tuple(shape) != (expected,):
            raise InvalidInputError(
                f"policy config: features x frame_stack give {expected} inputs, the model takes {shape}"
            )
        if obs_norm is not None and self.mean.shape != (expected,):
            raise InvalidInputError(
                f"obs_norm: mean has shape {self.mean.shape}, expected ({expected},)"
            )

    @property
    def env_kwargs(self) -> dict[str, Any]:
        return dict(self.config.get("env_kwargs") or {})

    def reset(self) -> None:
        """Starts a new episode: clears history, integrals and the residual base's state."""
        self._state = None
        self._history = None

    def batched(self, n: int) -> LearnedPolicy:
        """A copy for n parallel episodes (1 ≤ n ≤ ``MAX_BATCH_SIZE``, same model), on (n, dim)
        observations."""
        n = _core.check_int("n", n, 1, _core.MAX_BATCH_SIZE)
        return LearnedPolicy(self.model, self.config, self.obs_norm, n=n, algorithm=self.algorithm)

    def _ensure(self, n: int) -> tuple[ObsFeatures, ResidualBase | None]:
        if self._state is None or self._state[0] != n:
            base = ResidualBase(self.residual, n, per_env_reset=False) if self.residual else None
            self._state = (n, ObsFeatures(self.features_cfg, n, self._filtered), base)
            self._history = None
        return self._state[1], self._state[2]

    def _stack(self, x: np.ndarray) -> np.ndarray:
        if self.frame_stack == 1:
            return x
        d = x.shape[-1]
        if self._history is None or self._history.shape[0] != x.shape[0]:
            self._history = np.zeros((x.shape[0], d * self.frame_stack), np.float32)
        self._history = np.roll(self._history, -d, axis=-1)
        self._history[:, -d:] = x
        return self._history

    def normalize(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float32)
        if self.obs_norm is None:
            return x
        return np.clip((x - self.mean) / self.std, -self.clip_obs, self.clip_obs)

    @staticmethod
    def _check(obs: Any) -> np.ndarray:
        """``obs`` as float32, rejected before it reaches any state (frame history, features,
        residual base) unless it is a finite real observation or a batch of them."""
        a = np.asarray(obs)
        if a.dtype.kind not in "fiu":
            raise InvalidInputError(f"obs: expected real numbers, got dtype {a.dtype}")
        dims = (_core.OBS_DIM, _core.OBS_DIM_PRIVILEGED)
        if a.ndim not in (1, 2) or a.shape[-1] not in dims:
            raise InvalidInputError(
                f"obs: expected shape (25,), (28,) or (n, 25|28), got {a.shape}"
            )
        o = a.astype(np.float32)
        if not np.isfinite(o).all():
            bad = np.argwhere(~np.isfinite(o))[0].tolist()
            raise InvalidInputError(
                f"obs: must be finite, got {o[tuple(bad)]} at index {bad}; the policy's history "
                "is unchanged"
            )
        return o

    def __call__(self, obs: Any) -> np.ndarray:
        o = self._check(obs)
        single = o.ndim == 1
        o2 = o[None, :] if single else o
        feats, base = self._ensure(o2.shape[0])
        base_a = base(o2) if base is not None else None
        b = base.features(base_a) if base is not None and base_a is not None else None
        x = self._stack(feats(o2, b))
        pi, _ = self.model.predict(self.normalize(x), deterministic=True)
        pi = np.asarray(pi, dtype=np.float64).reshape(o2.shape[0], 3)
        if self.action is not None:
            a = nu_action(o2, pi, self.action)
        elif base is None or base_a is None:
            a = compose(None, pi, None)
        else:
            a = base.apply(base_a, pi)
        return a[0] if single else a


PPOPolicy = LearnedPolicy  # the name of versions ≤ 0.1


def _files() -> Path:
    return Path(str(resources.files("hsv_env.policies")))


#: What to install when stable-baselines3/torch are missing.
TRAIN_EXTRA_HINT = "pip install hsv_env[train]"


def _require_sb3(sb3: bool = True) -> None:
    """torch (which reads the weights) and, with ``sb3``, stable-baselines3, or the
    ``ModuleNotFoundError`` that names the extra."""
    try:
        import torch  # noqa: F401

        if sb3:
            import stable_baselines3  # noqa: F401
    except ImportError as e:
        raise ModuleNotFoundError(
            f"learned policies need stable-baselines3 and torch (the 'train' extra): {TRAIN_EXTRA_HINT}",
            name=getattr(e, "name", None) or "stable_baselines3",
        ) from e


def metadata(name: str = "ppo") -> dict[str, Any]:
    """The training metadata of a packaged policy."""
    if name not in PACKAGED:
        raise InvalidInputError(
            f"policy: {name!r} is not a packaged policy ({', '.join(PACKAGED)})"
        )
    return _read_json(_files() / f"{PACKAGED[name]}.json")


def variant(name: str) -> dict[str, Any]:
    """The sidecar of a packaged variant (`VARIANTS`), checked: the packaged policy it
    flies (``"policy"``, a residual one) and its residual overrides (``"residual"``: keys of
    `VARIANT_KEYS`); other keys (``"selection"``: how it was chosen) are the record."""
    if name not in VARIANTS:
        raise InvalidInputError(
            f"policy: {name!r} is not a packaged variant ({', '.join(VARIANTS)})"
        )
    path = _files() / f"{VARIANTS[name]}.json"
    meta = _read_json(path)
    if not isinstance(meta, dict):
        raise InvalidInputError(f"{path}: expected an object")
    base = meta.get("policy")
    if base not in PACKAGED:
        raise InvalidInputError(
            f"{path}: policy: {base!r} is not a packaged policy ({', '.join(PACKAGED)})"
        )
    over = meta.get("residual")
    if not isinstance(over, dict):
        raise InvalidInputError(f"{path}: residual: expected an object of overrides")
    reject_unknown(over, VARIANT_KEYS, f"{path}: residual.")
    return meta


def resolve(name_or_path: str | Path | None = None) -> tuple[Path, dict[str, Any]]:
    """The weights file (a packaged ``.pth`` or a model ``.zip``) and its ``"policy"`` entry
    for a packaged name or variant, run dir or model zip."""
    key = "ppo" if name_or_path is None else name_or_path
    if not isinstance(key, str | Path):
        raise InvalidInputError(f"policy: expected a name or a path, got {type(key).__name__}")
    if isinstance(key, str) and key in VARIANTS:
        meta = variant(key)
        wpath, entry = resolve(meta["policy"])
        cfg = dict(entry["policy_config"])
        if not cfg.get("residual"):
            raise InvalidInputError(f"policy: variant {key!r}: {meta['policy']!r} has no residual")
        cfg["residual"] = {**cfg["residual"], **meta["residual"]}
        return wpath, check_entry(
            {**entry, "policy_config": cfg}, _files() / f"{VARIANTS[key]}.json"
        )
    if isinstance(key, str) and key in PACKAGED:
        wpath = _files() / f"{PACKAGED[key]}.pth"
        meta_path = _files() / f"{PACKAGED[key]}.json"
        if not wpath.exists() or not meta_path.exists():
            raise FileNotFoundError(f"packaged policy {key!r} is not installed ({wpath})")
        packaged = _read_json(meta_path)
        found = packaged.get("policy") if isinstance(packaged, dict) else None
        if found is None:
            raise InvalidInputError(f"packaged policy {key!r}: metadata has no 'policy' entry")
        return wpath, check_entry(found, meta_path)
    p = Path(key)
    if p.is_dir():
        p = p / RUN_DIR_MODEL
    if p.suffix != ".zip":
        raise InvalidInputError(
            f"policy: {str(name_or_path)!r} is neither a packaged name "
            f"({', '.join([*PACKAGED, *VARIANTS])}), "
            "a run directory nor a model .zip"
        )
    if not p.exists():
        raise FileNotFoundError(f"no policy at {p}")
    side = p.with_name(p.stem + SIDECAR_SUFFIX)
    if not side.exists():
        raise InvalidInputError(
            f"policy: {p} has no {side.name} beside it (its normalisation and observation config); "
            "it cannot act as trained. Models saved by python -m hsv_env.train always have one."
        )
    return p, check_entry(_read_json(side), side)


def load(name_or_path: str | Path | None = None, reference: bool = False) -> LearnedPolicy:
    """Loads a packaged policy (default ``"ppo"``), a run directory or a saved model ``.zip``.
    Nothing in the files is executed: the weights are tensors read with ``weights_only=True``
    and checked against the sidecar's ``"model"`` entry
    ([`hsv_env.policies.weights.check_weights`][hsv_env.policies.weights.check_weights]). The policy acts through
    [`PolicyNetwork`][hsv_env.policies.weights.PolicyNetwork] (the network in the crate's arithmetic: the
    same actions, bit for bit, on every CPU); with ``reference=True``, through SB3's own torch
    network on the same weights ([`build`][hsv_env.policies.weights.build]), whose last bits
    depend on the CPU."""
    _require_sb3(sb3=bool(reference))
    wpath, entry = resolve(name_or_path)
    algo = str(entry.get("algorithm", "PPO")).upper()
    spec = entry.get("model")
    if spec is None and wpath.suffix == ".zip":
        spec = weights.legacy_model_spec(wpath)
    if spec is None:
        raise InvalidInputError(f"policy: {wpath}: the policy entry has no 'model' (architecture)")
    sd = weights.read_weights(wpath)
    model = weights.build(algo, spec, sd) if reference else weights.PolicyNetwork(algo, spec, sd)
    return LearnedPolicy(model, entry.get("policy_config"), entry.get("obs_norm"), algorithm=algo)


__all__ = [
    "PACKAGED",
    "VARIANTS",
    "LearnedPolicy",
    "PPOPolicy",
    "load",
    "metadata",
    "policy_entry",
    "resolve",
    "variant",
]
