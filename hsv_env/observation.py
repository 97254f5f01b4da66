"""Observation layout of HSVCentroid-v0 and :func:`decode_observation`.

Every entry is a physical value (SI: rad, rad/s, rad/s², m/s, m, Pa) divided by a fixed scale,
stored as float32 and clipped to ±10 (``OBS_BOUND``); nothing inside the flight envelope exceeds
1.0 in magnitude. Entries 25–27 exist only with ``observe_shift=True``.

======  =================================  ===========  ===================
index   name                               unit         scale (per 1.0)
======  =================================  ===========  ===================
0–2     p, q, r                            rad/s        30 °/s
3–5     p_ref, q_ref, r_ref                rad/s        30 °/s
6–8     p_ref_dot, q_ref_dot, r_ref_dot    rad/s²       30 °/s²
9–11    e_p, e_q, e_r (ω − ω_ref)          rad/s        10 °/s
12      alpha                              rad          12 °
13      beta                               rad          5 °
14      mu (bank)                          rad          180 °
15      V                                  m/s          5000 m/s
16      h                                  m            50 000 m
17      mach                               –            24
18      qbar                               Pa           200 000 Pa
19–21   delta_R, delta_L, delta_r          rad          20 °
22–24   previous action [δa, δe, δr]/20°   –            1
25–27   shift_x, shift_y, shift_z          m            2, 0.5, 0.5 m
======  =================================  ===========  ===================
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from .errors import InvalidInputError

OBS_DIM: int = _core.OBS_DIM
OBS_DIM_PRIVILEGED: int = _core.OBS_DIM_PRIVILEGED
OBS_BOUND: float = float(_core.OBS_BOUND)
OBS_NAMES: tuple[str, ...] = tuple(_core.OBS_NAMES)
OBS_SCALES: np.ndarray = np.asarray(_core.OBS_SCALES, dtype=np.float64)

_GROUPS: tuple[tuple[str, slice], ...] = (
    ("omega", slice(0, 3)),
    ("omega_ref", slice(3, 6)),
    ("omega_ref_dot", slice(6, 9)),
    ("rate_error", slice(9, 12)),
    ("alpha", slice(12, 13)),
    ("beta", slice(13, 14)),
    ("mu", slice(14, 15)),
    ("airspeed", slice(15, 16)),
    ("altitude", slice(16, 17)),
    ("mach", slice(17, 18)),
    ("qbar", slice(18, 19)),
    ("deflection", slice(19, 22)),
    ("previous_action", slice(22, 25)),
    ("shift", slice(25, 28)),
)


def decode_observation(obs: Any) -> dict[str, Any]:
    """Physical values of an observation (a vector of 25 or 28 entries, or a batch of them).

    Returns a dict: ``omega``, ``omega_ref``, ``omega_ref_dot``, ``rate_error`` (rad/s, rad/s²,
    arrays of 3), ``alpha``, ``beta``, ``mu`` (rad), ``airspeed`` (m/s), ``altitude`` (m),
    ``mach``, ``qbar`` (Pa), ``deflection`` ([δR, δL, δr], rad), ``previous_action``
    (normalised) and, for privileged observations, ``shift`` (m). Scalars are floats for a single
    observation and arrays of shape (n,) for a batch.
    """
    x = np.asarray(obs, dtype=np.float64)
    if x.ndim not in (1, 2) or x.shape[-1] not in (OBS_DIM, OBS_DIM_PRIVILEGED):
        raise InvalidInputError(
            f"observation must have {OBS_DIM} or {OBS_DIM_PRIVILEGED} entries "
            f"(optionally batched), got shape {x.shape}"
        )
    phys = x * OBS_SCALES[: x.shape[-1]]
    out: dict[str, Any] = {}
    for name, sl in _GROUPS:
        if sl.start >= x.shape[-1]:
            continue
        v = phys[..., sl]
        if sl.stop - sl.start == 1:
            out[name] = float(v[0]) if x.ndim == 1 else v[..., 0].copy()
        else:
            out[name] = v.copy()
    return out


def encode_observation(values: dict[str, Any], privileged: bool = False) -> np.ndarray:
    """Inverse of :func:`decode_observation` for a single observation (float32, clipped)."""
    dim = OBS_DIM_PRIVILEGED if privileged else OBS_DIM
    raw = np.zeros(dim, dtype=np.float64)
    for name, sl in _GROUPS:
        if sl.start >= dim:
            continue
        if name not in values:
            raise InvalidInputError(f"missing observation field {name!r}")
        raw[sl] = np.asarray(values[name], dtype=np.float64).reshape(-1)
    scaled = raw / OBS_SCALES[:dim]
    return np.clip(scaled, -OBS_BOUND, OBS_BOUND).astype(np.float32)


__all__ = [
    "OBS_BOUND",
    "OBS_DIM",
    "OBS_DIM_PRIVILEGED",
    "OBS_NAMES",
    "OBS_SCALES",
    "decode_observation",
    "encode_observation",
]
