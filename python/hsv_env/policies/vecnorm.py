"""VecNormalize statistics as JSON, not a pickle: what resuming training needs.

SB3's ``VecNormalize.save`` pickles the whole wrapper; loading such a file runs whatever it
contains. Training writes ``<stem>_vecnormalize.json`` instead ([`save`][hsv_env.policies.vecnorm.save]): the running mean,
variance and count of the observations and of the returns, and the settings (``norm_obs``,
``norm_reward``, ``clip_obs``, ``clip_reward``, ``gamma``, ``epsilon``), every float exactly
(JSON's shortest round-trip form). [`read`][hsv_env.policies.vecnorm.read] checks a file field by field; `load` wraps a
VecEnv in a ``VecNormalize`` with those statistics.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..files import read_text

SUFFIX = "_vecnormalize.json"
SETTINGS = ("norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon")
RMS_KEYS = ("mean", "var", "count")


def _rms(rms: Any) -> dict[str, Any]:
    return {"mean": np.asarray(rms.mean, np.float64).tolist(),
            "var": np.asarray(rms.var, np.float64).tolist(), "count": float(rms.count)}  # fmt: skip


def to_dict(vecnorm: Any) -> dict[str, Any]:
    """The statistics and settings of a ``VecNormalize``."""
    d: dict[str, Any] = {k: getattr(vecnorm, k) for k in SETTINGS}
    d = {k: (bool(v) if k.startswith("norm_") else float(v)) for k, v in d.items()}
    d["obs_rms"] = _rms(vecnorm.obs_rms)
    d["ret_rms"] = _rms(vecnorm.ret_rms)
    return d


def save(vecnorm: Any, path: str | Path) -> Path:
    """Writes ``vecnorm``'s statistics to ``path`` (JSON)."""
    path = Path(path)
    path.write_text(json.dumps(to_dict(vecnorm)))
    return path


def _finite(v: float) -> bool:
    """Whether ``v`` is finite as a float (an integer too large for a float is not)."""
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def _check_rms(name: str, d: Any) -> dict[str, Any]:
    if not isinstance(d, dict) or set(d) != set(RMS_KEYS):
        raise InvalidInputError(f"{name}: expected the keys {', '.join(RMS_KEYS)}")
    try:
        mean, var = np.asarray(d["mean"], np.float64), np.asarray(d["var"], np.float64)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"{name}: mean and var must be lists of numbers") from None
    if mean.shape != var.shape or mean.ndim > 1:
        raise InvalidInputError(f"{name}: mean and var must be vectors of one length")
    if not (np.isfinite(mean).all() and np.isfinite(var).all() and (var >= 0).all()):
        raise InvalidInputError(f"{name}: mean and var must be finite, var >= 0")
    c = d["count"]
    if isinstance(c, bool) or not isinstance(c, (int, float)) or not (_finite(c) and c > 0):
        raise InvalidInputError(f"{name}.count: must be a finite number > 0, got {c!r:.60}")
    return {"mean": mean, "var": var, "count": float(c)}


def read(path: str | Path) -> dict[str, Any]:
    """The checked contents of a file written by [`save`][hsv_env.policies.vecnorm.save]."""
    try:
        d = json.loads(read_text(path, "vecnorm"))  # a regular file, bounded
    except InvalidInputError:
        raise
    except (OSError, ValueError, RecursionError) as e:
        raise InvalidInputError(
            f"{path}: not a readable VecNormalize JSON ({type(e).__name__})"
        ) from None
    if not isinstance(d, dict):
        raise InvalidInputError(f"{path}: expected a JSON object")
    unknown = sorted(set(d) - {*SETTINGS, "obs_rms", "ret_rms"})
    if unknown:
        raise InvalidInputError(f"{unknown[0]}: unknown key in {path}")
    for k in SETTINGS:
        v = d.get(k)
        if k.startswith("norm_"):
            if not isinstance(v, bool):
                raise InvalidInputError(f"{k}: expected true or false, got {v!r}")
        elif isinstance(v, bool) or not isinstance(v, (int, float)) or not (_finite(v) and v > 0):
            raise InvalidInputError(f"{k}: expected a finite number > 0, got {v!r:.60}")
    if d["gamma"] > 1:
        raise InvalidInputError(f"gamma: must be in (0, 1], got {d['gamma']}")
    return {**{k: d[k] for k in SETTINGS}, "obs_rms": _check_rms("obs_rms", d.get("obs_rms")),
            "ret_rms": _check_rms("ret_rms", d.get("ret_rms"))}  # fmt: skip


def load(path: str | Path, venv: Any) -> Any:
    """``venv`` wrapped in a ``VecNormalize`` with the statistics of ``path``."""
    from stable_baselines3.common.vec_env import VecNormalize

    d = read(path)
    shape = tuple(venv.observation_space.shape)
    if d["obs_rms"]["mean"].shape != shape:
        raise InvalidInputError(
            f"obs_rms: has shape {d['obs_rms']['mean'].shape}, the env's observations {shape}"
        )
    vn = VecNormalize(venv, **{k: d[k] for k in SETTINGS})
    for name in ("obs_rms", "ret_rms"):
        rms = getattr(vn, name)
        rms.mean = d[name]["mean"].reshape(np.shape(rms.mean))
        rms.var = d[name]["var"].reshape(np.shape(rms.var))
        rms.count = d[name]["count"]
    return vn


__all__ = ["SUFFIX", "load", "read", "save", "to_dict"]
