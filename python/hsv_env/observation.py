"""Observation layout of HSVCentroid-v0 and [`decode_observation`][hsv_env.observation.decode_observation].

Every entry is a physical value (SI: rad, rad/s, rad/s², m/s, m, Pa) divided by a fixed scale,
stored as float32 and clipped to ±10 (``OBS_BOUND``); nothing inside the flight envelope exceeds
1.0 in magnitude. Entries 25–27 exist only with ``observe_shift=True``.

The table below is generated from the core's layout (``hsv_env._core.OBSERVATION_LAYOUT``).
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

#: The core's layout: one dict per group (name, start, stop, unit, scale, scale_text, entries).
OBSERVATION_LAYOUT: tuple[dict[str, Any], ...] = tuple(dict(g) for g in _core.OBSERVATION_LAYOUT)
#: Group name -> slice of the observation.
SLICES: dict[str, slice] = {g["name"]: slice(g["start"], g["stop"]) for g in OBSERVATION_LAYOUT}
_GROUPS: tuple[tuple[str, slice], ...] = tuple(SLICES.items())
#: The previous action [δa, δe, δr]/20° (normalised) inside an observation.
PREVIOUS_ACTION: slice = SLICES["previous_action"]


def _index_text(start: int, stop: int) -> str:
    return str(start) if stop - start == 1 else f"{start}–{stop - 1}"


#: The attitude task's layout (``HSVCentroidAttitude-v0``, docs/attitude.md): the rate task's,
#: with the angle references, their rates and the angle errors at 3–11.
ATTITUDE_OBSERVATION_LAYOUT: tuple[dict[str, Any], ...] = tuple(
    dict(g) for g in _core.ATTITUDE_OBSERVATION_LAYOUT
)
ATTITUDE_OBS_NAMES: tuple[str, ...] = tuple(_core.ATTITUDE_OBS_NAMES)
ATTITUDE_OBS_SCALES: np.ndarray = np.asarray(_core.ATTITUDE_OBS_SCALES, dtype=np.float64)
#: Group name -> slice of an attitude observation.
ATTITUDE_SLICES: dict[str, slice] = {
    g["name"]: slice(g["start"], g["stop"]) for g in ATTITUDE_OBSERVATION_LAYOUT
}


def layout_table(layout: tuple[dict[str, Any], ...] | None = None) -> str:
    """The layout as a Markdown table (the README's, generated; of ``layout``, default the rate
    task's)."""
    rows = [
        "| index | group | entries | unit | scale (physical value of 1.0) |",
        "|---|---|---|---|---|",
    ]
    for g in OBSERVATION_LAYOUT if layout is None else layout:
        rows.append(
            f"| {_index_text(g['start'], g['stop'])} | `{g['name']}` | {', '.join(g['entries'])} "
            f"| {g['unit']} | {g['scale_text']} |"
        )
    return "\n".join(rows) + "\n"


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
    """Inverse of [`decode_observation`][hsv_env.observation.decode_observation] for a single observation (float32, clipped)."""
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


__doc__ = (__doc__ or "") + "\n" + layout_table()

__all__ = [
    "ATTITUDE_OBSERVATION_LAYOUT",
    "ATTITUDE_OBS_NAMES",
    "ATTITUDE_OBS_SCALES",
    "ATTITUDE_SLICES",
    "OBSERVATION_LAYOUT",
    "PREVIOUS_ACTION",
    "SLICES",
    "layout_table",
    "OBS_BOUND",
    "OBS_DIM",
    "OBS_DIM_PRIVILEGED",
    "OBS_NAMES",
    "OBS_SCALES",
    "decode_observation",
    "encode_observation",
]
