"""Feasibility of the actuator faults (docs/model.md §7.1, docs/benchmark.md §3.2): the grid of
fault kind × surface × parameter bound × delay × flight condition on which the oracle and the
baselines are flown, and against which the ``faults`` suite's bounds are judged.

A *cell* is one fault kind on one surface with one parameter value (a bound of §3.2: λ = 0.3,
λ = 0.5, Δ ∈ {−3°, 0°, +3°}, ρ = 0.2, or any value given; ``delay``: the transport delay alone,
d ∈ {0, …, 4} steps, no fault) at one flight condition of the corridor (its corners and centre:
h0 ∈ {26, 34, 42} km × Mach {11, 18}, and 34 km at Mach 14.5). Each cell flies ``per_cell``
episodes drawn from ``HSVCentroidFaults-v0`` (shift severity, reference, model error, sensors and
fault onset as drawn there) with the fault and the initial altitude and Mach set; the delay of a
fault cell's episode k is ``DELAYS[k mod 5]``, so that every delay of the suite's range is
flown equally often. Episode k of cell c uses seed ``GRID_SEED_BASE + 100·c + k``, a tuning seed
(at or above ``hsv_env.suites.TUNING_SEED_MIN``), so the grid never touches a shipped suite.
``run_grid`` returns one row per cell and entry with its success count, overall and per
delay; ``markdown`` and ``flyability`` make the tables of docs/faults.md.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .. import _core
from .. import evaluation as ev
from ..entries import LABELS
from ..envs import HSVCentroidEnv
from ..errors import InvalidInputError
from ..registration import FAULTS_ENV_KWARGS
from ..tuning import tuning
from .statistics import paired_difference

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
    "delay": ("delay", (0.0, 1.0, 2.0, 3.0, 4.0)),
}
#: The delays (control steps) the fault cells' episodes cycle through: the range of
#: HSVCentroidFaults-v0's ``delay_steps`` (docs/benchmark.md §3.2).
DELAYS: tuple[int, ...] = tuple(
    range(int(FAULTS_ENV_KWARGS["delay_steps"][0]), int(FAULTS_ENV_KWARGS["delay_steps"][1]) + 1)
)
#: The least success rate of the oracle in a kind × surface × delay cell for the cell to count
#: as flyable (docs/benchmark.md §3.2).
FLYABLE_RATE = 0.98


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
    ``kinds`` only, each a list of 1 to [`MAX_VALUES`][hsv_env.analysis.fault_feasibility.MAX_VALUES] finite numbers (not booleans),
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
    ([`check_values`][hsv_env.analysis.fault_feasibility.check_values])."""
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
    env = HSVCentroidEnv(**FAULTS_ENV_KWARGS)
    sound: dict[float, float] = {}
    out = []
    for c, cell in enumerate(grid):
        h = cell.altitude_km * 1000.0
        if h not in sound:
            sound[h] = _speed_of_sound(env, h)
        for k in range(per_cell):
            seed = GRID_SEED_BASE + 100 * c + k
            if cell.kind == "delay":
                extra: dict[str, Any] = {"fault": {"kind": "none"}, "delay": int(cell.value)}
            else:
                fault = {"kind": cell.kind, "surface": cell.surface, cell.parameter: cell.value}
                extra = {"fault": fault, "delay": DELAYS[k % len(DELAYS)]}
            opts = {**extra, "initial": {"altitude": h, "velocity": cell.mach * sound[h]}}
            _, info = env.reset(seed=seed, options=opts)
            sc = info["scenario"]
            out.append({"id": f"cell{c:03d}-{k:02d}", "severity": sc["severity"], "seed": seed,
                        "cell": c, "options": sc})  # fmt: skip
    return out


def outcomes(
    grid: Sequence[Cell], eps: Sequence[Mapping[str, Any]], results: Mapping[str, Sequence[Any]]
) -> list[dict[str, Any]]:
    """One record per episode of the grid: its cell (``cell``, ``kind``, ``surface``,
    ``parameter``, ``value``, ``altitude_km``, ``mach``), ``id``, ``severity``, ``delay``, and per
    entry its ``success``, ``reason`` (the termination reason of a failure) and
    ``rms_after_onset`` (°/s, ``None`` when it failed)."""
    out = []
    for i, e in enumerate(eps):
        cell = grid[int(e["cell"])]
        rec: dict[str, Any] = {
            "cell": int(e["cell"]), "id": e["id"], "kind": cell.kind, "surface": cell.surface,
            "parameter": cell.parameter, "value": cell.value, "altitude_km": cell.altitude_km,
            "mach": cell.mach, "severity": e["severity"], "delay": int(e["options"]["delay"]),
            "success": {}, "reason": {}, "rms_after_onset": {},
        }  # fmt: skip
        for name, res in results.items():
            r = res[i]
            rec["success"][name] = bool(r.success)
            rec["reason"][name] = None if r.success else (r.termination_reason or "?")
            rms = r.metrics.get("rms_after_onset") if r.success else None
            rec["rms_after_onset"][name] = None if rms is None else float(rms)
        out.append(rec)
    return out


def tally(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per cell and entry (``kind``, ``surface``, ``parameter``, ``value``,
    ``altitude_km``, ``mach``, ``entry``, ``episodes``, ``successes``, ``rate``, ``reasons``, and
    ``by_delay``: delay (control steps) -> [successes, episodes]) from ``outcomes``."""
    rows = []
    cells_seen: dict[int, list[Mapping[str, Any]]] = {}
    for rec in records:
        cells_seen.setdefault(int(rec["cell"]), []).append(rec)
    for _, recs in sorted(cells_seen.items()):
        first = recs[0]
        for name in first["success"]:
            ok = sum(r["success"][name] for r in recs)
            reasons: dict[str, int] = {}
            by_delay: dict[int, list[int]] = {}
            for r in recs:
                d = by_delay.setdefault(int(r["delay"]), [0, 0])
                d[0] += int(r["success"][name])
                d[1] += 1
                if not r["success"][name]:
                    reasons[r["reason"][name]] = reasons.get(r["reason"][name], 0) + 1
            rows.append({**{k: first[k] for k in ("kind", "surface", "parameter", "value",
                                                   "altitude_km", "mach")},
                         "entry": name, "episodes": len(recs), "successes": ok,
                         "rate": ok / len(recs), "reasons": reasons,
                         "by_delay": dict(sorted(by_delay.items()))})  # fmt: skip
    return rows


def fly(policies: Mapping[str, Any], eps: Sequence[dict[str, Any]]) -> dict[str, list[Any]]:
    """Each entry of ``policies`` flown on ``eps`` (batched): its episode results."""
    with tuning():
        return {name: ev.run_batched(pol, eps) for name, pol in policies.items()}


def run_grid(
    policies: Mapping[str, Any], grid: Sequence[Cell], per_cell: int
) -> tuple[list[dict[str, Any]], dict[str, list[Any]]]:
    """Flies every entry of ``policies`` on the grid's episodes: the rows of ``tally``, and
    each entry's episode results."""
    eps = episodes(grid, per_cell)
    results = fly(policies, eps)
    return tally(outcomes(grid, eps, results)), results


def _fault_label(kind: str, surface: str) -> tuple[str, str]:
    return ("none (delay alone)", "-") if kind == "delay" else (kind, surface)


def _groups(
    records: Sequence[Mapping[str, Any]], key: Any
) -> dict[tuple[Any, ...], list[Mapping[str, Any]]]:
    out: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for r in records:
        out.setdefault(key(r), []).append(r)
    return out


def _rate(recs: Sequence[Mapping[str, Any]], name: str) -> str:
    ok = sum(r["success"][name] for r in recs)
    return f"{ok}/{len(recs)}"


def _header(first: Sequence[str], entries: Sequence[str]) -> list[str]:
    return [
        "| " + " | ".join([*first, *(LABELS.get(e, e) for e in entries)]) + " |",
        "|" + "---|" * (len(first) + len(entries)),
    ]


def summary(records: Sequence[Mapping[str, Any]], entries: Sequence[str]) -> str:
    """Successes/episodes per fault kind, surface and parameter value, over the flight
    conditions and delays (the delay-alone rows: per delay)."""
    out = _header(("fault", "surface", "value"), entries)
    groups = _groups(records, lambda r: (r["kind"], r["surface"], r["parameter"], r["value"]))
    for (kind, surface, param, value), recs in groups.items():
        k, srf = _fault_label(kind, surface)
        v = f"{value:g} steps" if kind == "delay" else f"{param} = {value:g}"
        out.append(f"| {k} | {srf} | {v} | " + " | ".join(_rate(recs, e) for e in entries) + " |")
    return "\n".join(out) + "\n"


def flyability(records: Sequence[Mapping[str, Any]], entries: Sequence[str]) -> str:
    """Successes/episodes per fault kind × surface × delay (over parameter values and flight
    conditions), the cells of the flyability rule of docs/benchmark.md §3.2: a cell where the
    oracle flies less than ``FLYABLE_RATE`` is marked."""
    oracle = "oracle" if "oracle" in entries else None
    out = _header(("fault", "surface", "delay (steps)"), entries)
    if oracle is not None:
        out[0] += " oracle ≥ 98 % |"
        out[1] += "---|"
    groups = _groups(records, lambda r: (r["kind"], r["surface"], r["delay"]))
    for (kind, surface, delay), recs in sorted(groups.items(), key=lambda kv: _order(kv[0])):
        k, srf = _fault_label(kind, surface)
        line = f"| {k} | {srf} | {delay} | " + " | ".join(_rate(recs, e) for e in entries) + " |"
        if oracle is not None:
            rate = sum(r["success"][oracle] for r in recs) / len(recs)
            line += " yes |" if rate >= FLYABLE_RATE else " **no** |"
        out.append(line)
    return "\n".join(out) + "\n"


def _order(key: tuple[Any, ...]) -> tuple[Any, ...]:
    kinds = tuple(PARAMETERS)
    surfaces = ("-", *_core.SURFACES)
    return (kinds.index(key[0]), surfaces.index(key[1]), *key[2:])


def paired_success(
    records: Sequence[Mapping[str, Any]], entries: Sequence[str], reference: str
) -> str:
    """The paired difference of success (percentage points, entry − ``reference``, on the same
    episodes) per fault kind and surface, with its 95 % bootstrap interval."""
    others = [e for e in entries if e != reference]
    out = _header(("fault", "surface", "episodes"), others)
    groups = _groups(records, lambda r: (r["kind"], r["surface"]))
    for (kind, surface), recs in sorted(groups.items(), key=lambda kv: _order(kv[0])):
        k, srf = _fault_label(kind, surface)
        y = [float(r["success"][reference]) for r in recs]
        cells = []
        for e in others:
            d = paired_difference([float(r["success"][e]) for r in recs], y)
            lo, hi = d["ci"]
            cells.append(f"{100 * d['mean']:+.1f} [{100 * lo:+.1f}, {100 * hi:+.1f}]")
        out.append(f"| {k} | {srf} | {len(recs)} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def markdown(rows: Sequence[Mapping[str, Any]], entries: Sequence[str]) -> str:
    """The grid as Markdown: one table per fault kind and parameter value; rows = surface ×
    flight condition, columns = entries, each cell ``successes/episodes``."""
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
    "DELAYS",
    "FLYABLE_RATE",
    "flyability",
    "fly",
    "markdown",
    "outcomes",
    "paired_success",
    "run_grid",
    "summary",
    "tally",
]
