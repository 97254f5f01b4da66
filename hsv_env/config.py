"""Constructor arguments of HSVCentroid-v0, shared by the single env, the native vector env and
the SB3 adapter, checked and flattened for the Rust core."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .errors import InvalidInputError
from .observation import OBS_DIM, OBS_DIM_PRIVILEGED
from .options import (
    PROFILE_ORDER,
    REFERENCE_KINDS,
    SEVERITIES,
    check_choice,
    check_float,
    check_int,
    check_vector,
    obs_noise_vector,
    weights,
)

#: Keys of ``reward_weights`` and their defaults (see the env docstring).
REWARD_DEFAULTS: dict[str, float] = {
    "tracking": 1.0,
    "effort": 0.05,
    "variation": 0.2,
    "termination": 50.0,
    "error_scale": 5.0,
    "fine_error_scale": 0.5,
}

#: Every constructor keyword with its default.
ENV_DEFAULTS: dict[str, Any] = {
    "severity": "moderate",
    "severity_weights": None,
    "profile_weights": None,
    "reference_weights": None,
    "reference_amplitude": (3.0, 3.0, 1.5),
    "reference_frequency": (0.1, 0.5),
    "obs_noise": 0.0,
    "aero_uncertainty": 0.0,
    "density_uncertainty": 0.0,
    "kappa": 0.05,
    "substeps": 2,
    "observe_shift": False,
    "randomize_initial": False,
    "reward_weights": None,
}


def core_config(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Checks env keyword arguments and returns the core's flat config dict."""
    for k in kwargs:
        if k not in ENV_DEFAULTS:
            raise InvalidInputError(
                f"unknown argument {k!r}; valid: {', '.join(sorted(ENV_DEFAULTS))}"
            )
    a = {**ENV_DEFAULTS, **kwargs}
    observe_shift = a["observe_shift"]
    if not isinstance(observe_shift, bool):
        raise InvalidInputError(f"observe_shift: expected a bool, got {observe_shift!r}")
    if not isinstance(a["randomize_initial"], bool):
        raise InvalidInputError("randomize_initial: expected a bool")
    dim = OBS_DIM_PRIVILEGED if observe_shift else OBS_DIM
    cfg: dict[str, Any] = {
        "severity": check_choice("severity", a["severity"], SEVERITIES),
        "reference_amplitude": check_vector("reference_amplitude", a["reference_amplitude"], 3),
        "reference_frequency": check_vector("reference_frequency", a["reference_frequency"], 2),
        "obs_noise": obs_noise_vector(a["obs_noise"], dim),
        "aero_uncertainty": check_float("aero_uncertainty", a["aero_uncertainty"]),
        "density_uncertainty": check_float("density_uncertainty", a["density_uncertainty"]),
        "kappa": check_float("kappa", a["kappa"]),
        "substeps": check_int("substeps", a["substeps"]),
        "observe_shift": observe_shift,
        "randomize_initial": a["randomize_initial"],
    }
    if a["severity_weights"] is not None:
        cfg["severity_weights"] = weights("severity_weights", a["severity_weights"], SEVERITIES)
    if a["profile_weights"] is not None:
        cfg["profile_weights"] = weights("profile_weights", a["profile_weights"], PROFILE_ORDER)
    if a["reference_weights"] is not None:
        cfg["reference_weights"] = weights(
            "reference_weights", a["reference_weights"], REFERENCE_KINDS
        )
    rw = a["reward_weights"]
    if rw is not None:
        if not isinstance(rw, Mapping):
            raise InvalidInputError("reward_weights: expected a dict")
        for k, v in rw.items():
            if k not in REWARD_DEFAULTS:
                raise InvalidInputError(
                    f"reward_weights: unknown key {k!r}; valid: {', '.join(REWARD_DEFAULTS)}"
                )
            cfg[f"reward_{k}"] = check_float(f"reward_weights[{k!r}]", v)
    return cfg
