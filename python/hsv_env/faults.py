"""Feasibility of the actuator faults (docs/model.md §7.1, docs/benchmark.md §3.2): the grid of
fault kind × surface × flight condition × parameter bound on which the oracle and the baselines
are flown before the ``faults`` suite is fixed.

A *cell* is one fault kind on one surface with one parameter value (a bound of §3.2: λ = 0.3,
Δ ∈ {−3°, 0°, +3°}, ρ = 0.2, or any value given; ``delay``: the transport delay alone, d ∈ {0,
1, 2, 4} steps, no fault) at one flight condition of the corridor (its
corners and centre: h0 ∈ {26, 34, 42} km × Mach {11, 18}, and 34 km at Mach 14.5). Each cell
flies ``per_cell`` episodes drawn from ``HSVCentroidFaults-v0`` (shift severity, reference,
model error, sensors, fault onset and delay as drawn there) with the fault (or the delay) and the initial
altitude and Mach set: episode k of cell c uses seed ``GRID_SEED_BASE + 100·c + k``, a tuning
seed (at or above `hsv_env.suites.TUNING_SEED_MIN`), so the grid never touches a shipped
suite. [`run_grid`][hsv_env.faults.run_grid] returns one row per cell and entry with its success count.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from . import _core
from .errors import InvalidInputError

#: Seeds of the grid's episodes (tuning seeds: disjoint from every shipped suite).
GRID_SEED_BASE = 850_000
#: The corridor's corners and centre (docs/benchmark.md §2): (h0 km, Mach).
CONDITIONS: tuple[tuple[float, float], ...] = (
    (26.0, 11.0), (26.0, 18.0), (34.0, 11.0), (34.0, 18.0), (42.0, 11.0), (42.0, 18.0), (34.0, 14.5),
)  # fmt: skip
#: The parameter of each fault kind, with the values of the grid (the §3.2 bounds' hard ends).
#: ``delay`` is the transport delay alone (no fault), in control steps.
PARAMETERS: dict[str, tuple[str, tuple[float, ...]]] = {
    "effectiveness": ("effectiveness", (0.3, 0.5)),
    "stuck": ("offset", (-3.0, 0.0, 3.0)),
    "rate_limit": ("rate_factor", (0.2,)),
    "delay": ("delay", (0.0, 1.0, 2.0, 4.0)),
}


@dataclass(frozen=True)
class Cell:
    """One fault (kind, surface, parameter value) at one flight condition (h0 km, Mach)."""

    kind: str
    surface: str
    value: float
    altitude_km: float
    mach: float

    @property
    def parameter(self) -> str:
        return PARAMETERS[self.kind][0]

    def label(self) -> str:
        return f"{self.kind}/{self.surface}/{self.parameter}={self.value:g}@{self.altitude_km:g}km,M{self.mach:g}"


#: Most parameter values of one kind in a grid.
MAX_VALUES = 32


def check_values(values: Any, kinds: Sequence[str]) -> dict[str, tuple[float, ...]]:
    """``values`` (kind -> list of parameter values) checked: a mapping of the selected
    ``kinds`` only, each a list of 1 to [`MAX_VALUES`][hsv_env.faults.MAX_VALUES] finite numbers (not booleans),
    whole numbers of control steps for ``delay``; each error names ``values.<kind>``."""
    if values is None:
        return {}
    if not isinstance(values, Mapping):
        raise InvalidInputError(f"values: expected a mapping of kind -> list, got {values!r:.80}")
    out = {}
    for kind, vals in values.items():
        if kind not in kinds:
            raise InvalidInputError(
                f"values.{kind}: not a selected kind ({', '.join(kinds)})"[:300]
            )
        if not isinstance(vals, list | tuple) or not 1 <= len(vals) <= MAX_VALUES:
            raise InvalidInputError(f"values.{kind}: expected a list of 1 to {MAX_VALUES} numbers")
        for v in vals:
            try:
                f = float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None
            except OverflowError:
                f = None
            if f is None or not math.isfinite(f) or (kind == "delay" and f != int(f)):
                want = "a whole number of control steps" if kind == "delay" else "a finite number"
                raise InvalidInputError(f"values.{kind}: {v!r:.40} is not {want}")
        out[kind] = tuple(float(v) for v in vals)
    return out


def cells(
    kinds: Iterable[str] = tuple(PARAMETERS),
    surfaces: Iterable[str] = tuple(_core.SURFACES),
    conditions: Iterable[tuple[float, float]] = CONDITIONS,
    values: Mapping[str, Sequence[float]] | None = None,
) -> list[Cell]:
    """Every cell of the grid, in order kind, surface, value, condition. ``values`` are checked
    ([`check_values`][hsv_env.faults.check_values])."""
    kinds = tuple(kinds)
    values = check_values(values, kinds)
    out = []
    for kind in kinds:
        if kind not in PARAMETERS:
            raise InvalidInputError(f"kind: {kind!r} is not one of {', '.join(PARAMETERS)}")
        vals = values.get(kind, PARAMETERS[kind][1])
        for surface in ("-",) if kind == "delay" else surfaces:
            if kind != "delay" and surface not in _core.SURFACES:
                raise ValueError(f"surface: {surface!r} is not one of {', '.join(_core.SURFACES)}")
            for v in vals:
                for h, m in conditions:
                    out.append(Cell(kind, surface, float(v), float(h), float(m)))
    return out


def _speed_of_sound(env: Any, altitude_m: float) -> float:
    """a(h) of the env's atmosphere, read back from a reset at that altitude (m/s)."""
    _, info = env.reset(seed=0, options={"initial": {"altitude": altitude_m, "velocity": 4000.0}})
    return 4000.0 / info["mach"]


def episodes(grid: Sequence[Cell], per_cell: int) -> list[dict[str, Any]]:
    """The episodes of the grid: drawn from HSVCentroidFaults-v0, the cell's fault and initial
    condition set (fully resolved options)."""
    from .envs import HSVCentroidEnv
    from .registration import FAULTS_ENV_KWARGS

    env = HSVCentroidEnv(**FAULTS_ENV_KWARGS)
    sound: dict[float, float] = {}
    out = []
    for c, cell in enumerate(grid):
        h = cell.altitude_km * 1000.0
        if h not in sound:
            sound[h] = _speed_of_sound(env, h)
        if cell.kind == "delay":
            extra: dict[str, Any] = {"fault": {"kind": "none"}, "delay": int(cell.value)}
        else:
            extra = {
                "fault": {"kind": cell.kind, "surface": cell.surface, cell.parameter: cell.value}
            }
        for k in range(per_cell):
            seed = GRID_SEED_BASE + 100 * c + k
            opts = {**extra, "initial": {"altitude": h, "velocity": cell.mach * sound[h]}}
            _, info = env.reset(seed=seed, options=opts)
            sc = info["scenario"]
            out.append({"id": f"cell{c:03d}-{k:02d}", "severity": sc["severity"], "seed": seed,
                        "cell": c, "options": sc})  # fmt: skip
    return out


def run_grid(
    policies: Mapping[str, Any], grid: Sequence[Cell], per_cell: int
) -> tuple[list[dict[str, Any]], dict[str, list[Any]]]:
    """Flies every entry of ``policies`` on the grid's episodes (batched): one row per cell and
    entry (``kind``, ``surface``, ``parameter``, ``value``, ``altitude_km``, ``mach``, ``entry``,
    ``episodes``, ``successes``, ``rate``, ``reasons``), and each entry's episode results."""
    from . import evaluation as ev
    from .tuning import tuning

    eps = episodes(grid, per_cell)
    results: dict[str, list[Any]] = {}
    with tuning():
        for name, pol in policies.items():
            results[name] = ev.run_batched(pol, eps)
    rows = []
    for c, cell in enumerate(grid):
        idx = [i for i, e in enumerate(eps) if e["cell"] == c]
        for name, res in results.items():
            rs = [res[i] for i in idx]
            ok = sum(r.success for r in rs)
            reasons: dict[str, int] = {}
            for r in rs:
                if not r.success:
                    reasons[r.termination_reason or "?"] = (
                        reasons.get(r.termination_reason or "?", 0) + 1
                    )
            rows.append({"kind": cell.kind, "surface": cell.surface, "parameter": cell.parameter,
                         "value": cell.value, "altitude_km": cell.altitude_km, "mach": cell.mach,
                         "entry": name, "episodes": len(rs), "successes": ok,
                         "rate": ok / len(rs), "reasons": reasons})  # fmt: skip
    return rows, results


def markdown(rows: Sequence[Mapping[str, Any]], entries: Sequence[str]) -> str:
    """The grid as Markdown: one table per fault kind and parameter value; rows = surface ×
    flight condition, columns = entries, each cell ``successes/episodes``."""
    from .entries import LABELS

    out = []
    keys = []
    for r in rows:
        k = (r["kind"], r["parameter"], r["value"])
        if k not in keys:
            keys.append(k)
    for kind, param, value in keys:
        sub = [r for r in rows if (r["kind"], r["parameter"], r["value"]) == (kind, param, value)]
        out.append(f"\n**{kind}, {param} = {value:g}**\n")
        out.append(
            "| surface | h0 (km) | Mach | " + " | ".join(LABELS.get(e, e) for e in entries) + " |"
        )
        out.append("|---|---|---|" + "---|" * len(entries))
        seen = []
        for r in sub:
            key = (r["surface"], r["altitude_km"], r["mach"])
            if key in seen:
                continue
            seen.append(key)
            cellrows = {
                x["entry"]: x for x in sub if (x["surface"], x["altitude_km"], x["mach"]) == key
            }
            vals = []
            for e in entries:
                x = cellrows.get(e)
                vals.append("-" if x is None else f"{x['successes']}/{x['episodes']}")
            out.append(f"| {key[0]} | {key[1]:g} | {key[2]:g} | " + " | ".join(vals) + " |")
        tot = {
            e: (
                sum(x["successes"] for x in sub if x["entry"] == e),
                sum(x["episodes"] for x in sub if x["entry"] == e),
            )
            for e in entries
        }
        out.append("| **all** | | | " + " | ".join(f"**{s}/{n}**" for s, n in tot.values()) + " |")
    return "\n".join(out) + "\n"


__all__ = [
    "CONDITIONS",
    "GRID_SEED_BASE",
    "PARAMETERS",
    "Cell",
    "cells",
    "episodes",
    "markdown",
    "run_grid",
]
