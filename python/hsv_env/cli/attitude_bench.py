"""The attitude suites of ``python -m hsv_env.bench`` (docs/attitude.md): ``--suite attitude``
(250 episodes per severity) and ``--suite attitude_faults`` (250 per fault kind), flown on
HSVCentroidAttitude-v0.

Every entry of :data:`hsv_env.entries.ATTITUDE_NAMES` (the two-loop controllers) flies the
suite batched on the Rust vector env (``--controllers`` picks some; ``oracle``, the planner on
the angle objective, and ``attitude_p:mpc``, the planner on the nominal model under the
proportional outer loop, fly only when named: each costs about 1 ms per control step). The paired
tables are those of docs/benchmark.md §4 on ``angle_rms_after_onset`` (the weighted angle error
after the onset, degrees), against TSMC two-loop (``attitude:tsmc``) unless ``--reference``
names another two-loop entry: per severity on ``attitude``; on ``attitude_faults`` per fault
kind, per faulty surface and per delay, success first, then the paired metric combined and per
axis (α, β, μ) over the episodes both entries fly. Writes ``paired.md``, ``paired.json``,
``results.md``, ``results.csv``, ``episodes.csv``, ``timing.json`` and, on ``attitude``, the
``performance_profile.png`` and ``paired_difference.png`` figures to ``--out`` (``--policy
PATH``: a policy trained on the attitude task flies beside them, labelled with its path), and with
``--update-readme FILE`` pastes the paired tables between the ``bench-attitude`` (or
``bench-attitude-faults``) markers of FILE.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core, entries, figures
from .. import evaluation as ev
from .. import statistics as st
from ..entries import ATTITUDE_NAMES, ATTITUDE_PLANNER, ATTITUDE_REFERENCE, LABELS
from ._common import Outputs, UsageError, marked_files, names, paste

#: What the attitude suites may fly: the two-loop entries and the oracle (by name only).
CHOICES: tuple[str, ...] = (*ATTITUDE_NAMES, ATTITUDE_PLANNER, entries.ORACLE)
#: The combined metric and its axes (docs/attitude.md).
METRIC = "angle_rms_after_onset"
AXES: tuple[str, ...] = tuple(f"{METRIC}_{a}" for a in ("alpha", "beta", "mu"))
#: The unit of the tables' metric.
UNIT = "° (weighted: 1, 4, 0.25 for α, β, μ)"


def _heading(unit: str, flown: bool):
    def heading(g: Any, rs: Any) -> str:
        ref = next((r for r in rs if r.get("reference")), rs[0])
        pairs = "episodes both the entry and the reference fly" if flown else "paired episodes"
        return (f"**{g}** ({ref['episodes']} episodes; {ref['metric']} in {unit}; {pairs}; "
                f"reference {ref.get('label', ref['entry'])})")  # fmt: skip

    return heading


def _axis_column(axis: str) -> st.Column:
    name = axis.rsplit("_", 1)[-1]
    return (f"Δ {name} [95 % CI]",
            lambda r: "–" if r.get("reference") else st.fmt_ci(r[f"diff_{axis}"], r[f"diff_{axis}_ci"], 4,
                                                                 signed=True))  # fmt: skip


#: The faults columns of :data:`hsv_env.statistics.FLOWN_PAIRED_COLUMNS`, with the angle axes.
FLOWN_COLUMNS: tuple[st.Column, ...] = tuple(
    c for c in st.FLOWN_PAIRED_COLUMNS if not c[0].startswith("Δ ")
)[:5] + tuple(_axis_column(a) for a in AXES) + tuple(
    c for c in st.FLOWN_PAIRED_COLUMNS if not c[0].startswith("Δ ")
)[5:]  # fmt: skip


def _by(results: dict[str, list[ev.EpisodeResult]]) -> dict[str, list[dict[str, Any]]]:
    return {
        n: [{"id": r.id, "severity": r.severity, "fault": r.fault_kind, "surface": r.fault_surface,
             "delay": r.delay, "success": r.success, "metrics": r.metrics} for r in rs]
        for n, rs in results.items()
    }  # fmt: skip


def tables(results: dict[str, list[ev.EpisodeResult]], reference: str, faults: bool) -> str:
    """The paired tables: per severity, or per fault kind, surface and delay (``faults``)."""
    floor = entries.ORACLE if entries.ORACLE in results else None
    by = _by(results)
    if not faults:
        rows = st.paired_table(by, reference, floor, METRIC, ev.SEVERITIES)
        for r in rows:
            r["label"] = LABELS.get(r["entry"], r["entry"])
        return st.markdown(rows, st.PAIRED_COLUMNS, "severity", ev.SEVERITIES,
                           _heading(UNIT, False))  # fmt: skip
    ref = results[reference]
    kinds = [k for k in _core.FAULT_KINDS if any(r.fault_kind == k for r in ref)]
    delays = sorted({r.delay for r in ref})
    out = []
    for key, groups, title in (
        ("fault", kinds, "Per fault kind"),
        ("surface", list(_core.SURFACES), "Per faulty surface (episodes with a fault)"),
        ("delay", delays, "Per transport delay (control steps of 10 ms, every kind)"),
    ):
        rows = st.paired_table(by, reference, floor, METRIC, groups, group_key=key,
                               flown_pairs=True, axes=AXES)  # fmt: skip
        for r in rows:
            r["label"] = LABELS.get(r["entry"], r["entry"])
        out.append(f"**{title}**\n\n" + st.markdown(rows, FLOWN_COLUMNS, key, groups,
                                                      _heading(UNIT, True)))  # fmt: skip
    return "\n".join(out)


def _write_rows(rows: list[dict[str, Any]], path: Path) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def run_attitude(a: argparse.Namespace, suite: dict[str, Any], argv: list[str] | None) -> int:
    """Flies an attitude suite with the parsed ``python -m hsv_env.bench`` arguments ``a``."""
    faults = suite.get("group_key") == "fault"
    block = "bench-attitude-faults" if faults else "bench-attitude"
    texts = marked_files(a.update_readme, (block,))
    controllers = (
        names(a.controllers, "--controllers", CHOICES) if a.controllers else list(ATTITUDE_NAMES)
    )
    reference = ATTITUDE_REFERENCE if a.reference == entries.REFERENCE else a.reference
    if reference not in ATTITUDE_NAMES:
        raise UsageError(f"--reference: {reference!r} is not one of {', '.join(ATTITUDE_NAMES)}")
    if reference not in controllers:
        controllers.insert(0, reference)
    learned: dict[str, Any] = {}
    for path in a.policy:  # a policy trained on the attitude task, an entry labelled by its path
        from ..policies import load

        try:
            learned[path] = load(path)
        except (ValueError, OSError) as e:
            raise UsageError(f"--policy {path}: {e}") from None
    if learned:
        import torch

        torch.set_num_threads(1)
    preset = a.preset or "realistic"
    name = suite.get("name", a.suite)
    eps = suite["episodes"]
    print(f"suite {name} ({len(eps)} episodes, attitude task), preset {preset}", file=sys.stderr)
    results: dict[str, list[ev.EpisodeResult]] = {}
    timing: dict[str, Any] = {}
    rows: list[dict[str, Any]] = []
    for n in [*controllers, *learned]:
        pol = learned[n] if n in learned else entries.make(n, preset)
        t0 = time.perf_counter()
        res = ev.run_suite(pol, suite, batched=not a.single)
        dt = time.perf_counter() - t0
        results[n] = res
        timing[n] = {"episodes": len(res), "seconds": dt, "episodes_per_s": len(res) / dt}
        rows += ev.summarize(res, LABELS.get(n, n))
        print(f"{LABELS.get(n, n)}: {len(res)} episodes in {dt:.1f} s", file=sys.stderr)
    cmd = "python -m hsv_env.bench " + " ".join(argv if argv is not None else sys.argv[1:])
    head = (
        f"Suite `{name}` ({len(eps)} episodes, realistic conditions, HSVCentroidAttitude-v0; "
        f"`{preset}` gains), every entry on the same episodes. `{METRIC}` in {UNIT}; 95 % "
        "intervals: Wilson for success, percentile bootstrap otherwise; verdict: the paired "
        f"interval against {LABELS.get(reference, reference)} excludes zero (better / worse) or "
        f"not (tie). Made by `{cmd.strip()}` on {ev.cpu_model()}.\n\n"
    )
    paired_md = head + tables(results, reference, faults)
    md = paired_md + "\n**All metrics** (per entry, unpaired)\n" + ev.to_markdown(rows)
    with Outputs() as out:
        o = a.out
        out.path(o / "paired.md").write_text(paired_md)
        out.path(o / "results.md").write_text(md)
        _write_rows(rows, out.path(o / "results.csv"))
        out.path(o / "results.json").write_text(json.dumps(rows, indent=1, default=float))
        ep_rows = [
            {"controller": n, "id": r.id, "severity": r.severity,
             **{k: getattr(r, k) for k in ev.FAULT_FIELDS}, "success": r.success,
             "steps": r.steps, "termination_reason": r.termination_reason or "", **r.metrics}
            for n, rs in results.items() for r in rs
        ]  # fmt: skip
        _write_rows(ep_rows, out.path(o / "episodes.csv"))
        out.path(o / "timing.json").write_text(json.dumps(timing, indent=1))
        if not faults:  # the figures of docs/benchmark.md §4, per severity
            title = f"suite {name}: {len(eps)} episodes, attitude task"
            note = f"{cmd.strip()} on {ev.cpu_model()}"
            figures.performance_profile(results, out.path(o / "performance_profile.png"),
                                        ev.SEVERITIES, f"Performance profile, {title}", METRIC,
                                        note=note, unit="° weighted")  # fmt: skip
            rows_p = st.paired_table(_by(results), reference, None, METRIC, ev.SEVERITIES)
            for r in rows_p:
                r["label"] = LABELS.get(r["entry"], r["entry"])
            figures.paired_difference_plot(rows_p, out.path(o / "paired_difference.png"),
                                           ev.SEVERITIES,
                                           f"Paired difference to {LABELS.get(reference, reference)}, {title}",
                                           note=note, unit="° weighted")  # fmt: skip
        for path, text in texts.items():
            out.path(path).write_text(paste(text, {block: paired_md}))
    print(md)
    means = {n: float(np.mean([r.metrics[METRIC] for r in rs])) for n, rs in results.items()}
    print(f"wrote {a.out}/paired.md, results.md, results.csv, results.json, episodes.csv, "
          f"timing.json; mean {METRIC}: {json.dumps(means)}", file=sys.stderr)  # fmt: skip
    return 0
