"""The benchmark: ``python -m hsv_env.bench`` (what ``make bench`` runs).

Evaluates every entry of [`hsv_env.entries`][hsv_env.entries] (the shipped learned policies, the sliding-mode
controllers, a trim-hold reference and the oracle floor) on a suite (docs/benchmark.md §3–§4),
and any policy of one's own (``--policy PATH``, an entry labelled with its path), every entry
batched on the Rust vector env: ``public`` by default (realistic conditions),
``--suite ideal`` for the paper's setting, ``--suite faults`` for the actuator faults and delay of
HSVCentroidFaults-v0 (tables per fault kind, per faulty surface and per delay: success first, then
``rms_after_onset`` combined and per axis, paired over the episodes both entries fly, with the
number of pairs), ``--suite attitude`` and ``--suite attitude_faults`` for the attitude task
(HSVCentroidAttitude-v0, ``run_attitude``: the two-loop entries against TSMC two-loop), or a
JSON path. The sliding-mode controllers use the
gain preset of the suite's conditions (``realistic`` or ``ideal``; ``--preset`` overrides), and
``--env-kwargs`` (a JSON object of HSVCentroid-v0 keywords, e.g. ``'{"observe_shift": true}'``)
sets the env every episode runs in. Writes to ``--out``:

- ``paired.md`` / ``paired.csv`` / ``paired.json``: the headline table of docs/benchmark.md §4,
  per severity and entry: success with its Wilson interval, IQM, mean and p95 of
  ``rms_after_onset`` with bootstrap intervals, the paired difference to ``--reference`` (TSMC
  by default) with its interval, P(better than the reference), the verdict (better / worse /
  tie: whether the paired interval excludes zero) and the paired excess over the oracle (listed,
  never ranked); printed first;
- ``performance_profile.png`` (fraction of episodes with ``rms_after_onset`` ≤ τ per severity)
  and ``paired_difference.png`` (each entry's paired difference to the reference);
- ``results.md``: paired.md, then a markdown table per severity (success %, ``rms_after_onset`` mean and IQM
  with 95 % bootstrap intervals and p95, whole-episode RMS per axis, peak q error after the
  onset, control variation, saturation), also printed;
- ``results.csv`` and ``results.json``: the same rows (every metric's mean, IQM, p95 and the
  intervals of the mean and IQM), and ``episodes.csv``: every episode's metrics, with its
  ``fault_kind``, ``fault_surface`` (``none`` without a fault) and ``delay`` to group by; ``entries.json``:
  what each entry is (one of the registry's, or a ``--policy`` path as given);
- ``rms_boxplot.png``: RMS rate error per severity and controller, with each one's success %;
- ``tracking.png``: p, q, r tracking, rate errors, δa, δe, δr and the shift of one scenario for
  every controller (axes clipped to the controllers' range: the trim hold diverges);
- ``learning_curve.png``: the validation curve of ``--run-dir`` (a training run), or of the
  shipped policy's training metadata;
- ``timing.json``: suite sweep speed (episodes/s) per controller;
- with ``--update-readme FILE`` (repeatable), into each FILE where its markers are: the full
  paired tables (``bench``), the compact table of [`hsv_env.analysis.statistics.summary_markdown`][hsv_env.analysis.statistics.summary_markdown]
  (``bench-summary``: one row per entry, one cell per severity) and the "which controller when"
  box of [`choice_markdown`][hsv_env.cli.bench.choice_markdown] (``bench-choice``); ``bench-ideal*`` for the ideal suite,
  ``bench-faults`` (the paired tables) and ``bench-faults-success`` (success per kind and per
  delay, docs/faults.md) for the faults suite. The README carries the compact tables and the
  box, docs/results.md the full ones.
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

from .. import _core, entries, oracle_results
from .. import evaluation as ev
from ..analysis import figures
from ..analysis import statistics as st
from ..entries import ATTITUDE_NAMES, ATTITUDE_REFERENCE, LABELS, LEARNED
from ..policies import POLICY_NAME, _files, load
from ._common import (
    ArgumentParser,
    HelpFormatter,
    Outputs,
    UsageError,
    default_out,
    json_file,
    json_value,
    marked_files,
    names,
    paste,
    run,
)

#: Every entry of the registry, in table order (the oracle last).
ALL_CONTROLLERS = entries.NAMES


def _episode_rows(results: dict[str, list[ev.EpisodeResult]]) -> list[dict[str, Any]]:
    """The rows of ``episodes.csv``: one per entry and episode, every metric."""
    return [
        {"controller": n, "id": r.id, "severity": r.severity,
         **{k: getattr(r, k) for k in ev.FAULT_FIELDS}, "success": r.success,
         "steps": r.steps, "termination_reason": r.termination_reason or "", **r.metrics}
        for n, rs in results.items() for r in rs
    ]  # fmt: skip


def _env_kwargs(text: str | None) -> dict[str, Any]:
    """``--env-kwargs``: a JSON object (checked here for its shape; the env checks the keys)."""
    if text is None:
        return {}
    value = json_value(text, "--env-kwargs")
    if not isinstance(value, dict):
        raise ValueError(f"--env-kwargs: expected a JSON object, got {text!r}")
    return value


def _write_rows(rows: list[dict[str, Any]], path: Path) -> None:
    keys = list(rows[0])
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def boxplot(results: dict[str, list[ev.EpisodeResult]], path: Path) -> None:
    """RMS error per severity and controller with success % ([`hsv_env.analysis.figures.boxplot`][hsv_env.analysis.figures.boxplot])."""
    figures.boxplot(results, path, ev.SEVERITIES)


def tracking_plot(
    histories: dict[str, ev.EpisodeResult],
    path: Path,
    title: str,
    onset: float | None = None,
    fault: dict[str, Any] | None = None,
) -> None:
    """Tracking, errors, commands, surfaces and shift of one scenario
    ([`hsv_env.analysis.figures.tracking_figure`][hsv_env.analysis.figures.tracking_figure])."""
    figures.tracking_figure(histories, path, title, onset, fault)


def learning_curve(meta_path: Path, path: Path) -> bool:
    """Plots the validation curve of a training run's metadata.json."""
    if meta_path.is_dir():
        meta_path = meta_path / "metadata.json"
    if not meta_path.exists():
        return False
    meta = json_file(meta_path, "--run-dir")
    if not isinstance(meta, dict):
        raise UsageError(f"--run-dir: {meta_path} is not a training run's metadata (a JSON object)")
    curve = meta.get("learning_curve", [])
    if not curve:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = [c["timesteps"] for c in curve]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.5))
    a1.plot(steps, [100 * c["success_rate"] for c in curve], "o-")
    a1.set_xlabel("environment steps")
    a1.set_ylabel("validation success [%]")
    a2.plot(steps, [c["rms_mean"] for c in curve], "o-")
    a2.set_yscale("log")
    a2.set_xlabel("environment steps")
    a2.set_ylabel("validation mean RMS error [deg/s]")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.bench", _main, argv)


#: The delays of the faults tables' per-delay groups (docs/benchmark.md §3.2: 0…4 control steps).
FAULT_DELAYS: tuple[int, ...] = ev.FAULT_DELAYS


def fault_tables(
    results: dict[str, list[ev.EpisodeResult]],
    episodes: list[dict[str, Any]],
    reference: str,
    floor: str | None,
) -> str:
    """The paired tables of the ``faults`` suite (docs/benchmark.md §3.2): per fault kind, per
    faulty surface (the episodes with a fault) and per delay, each entry against ``reference``:
    success with its Wilson interval first, then ``rms_after_onset`` combined and per axis
    (p, q, r) paired over the episodes both fly, with the number of pairs, and the oracle's
    excess on the episodes both it and the entry fly (`hsv_env.analysis.statistics.FLOWN_PAIRED_COLUMNS`).
    The groups come from each result's ``fault_kind``, ``fault_surface`` and ``delay``
    ([`hsv_env.evaluation.paired_groups`][hsv_env.evaluation.paired_groups]); the delays of the suite beyond
    [`FAULT_DELAYS`][hsv_env.cli.bench.FAULT_DELAYS] get groups of their own."""
    del episodes  # the results carry their episode's fault and delay
    out = []
    for key, title, groups, labels, rows in ev.paired_groups(results, reference, floor, "fault"):
        for r in rows:
            r["label"] = LABELS.get(r["entry"], r["entry"])
        out.append(f"**{title}**\n\n" + st.flown_paired_markdown(rows, groups, key, labels))
    return "\n".join(out)


def fault_success_markdown(results: dict[str, list[ev.EpisodeResult]]) -> str:
    """The success of every entry on the ``faults`` suite, per fault kind (with its 95 % Wilson
    interval) and per delay (the compact headline of docs/faults.md, success first)."""
    first = next(iter(results.values()))
    kinds = [k for k in _core.FAULT_KINDS if any(r.fault_kind == k for r in first)]
    delays = sorted({r.delay for r in first})

    def cell(rs: list[ev.EpisodeResult], wilson: bool) -> str:
        ok = sum(r.success for r in rs)
        if not rs:
            return "–"
        if not wilson:
            return f"{100 * ok / len(rs):.1f}"
        lo, hi = st.wilson_ci(ok, len(rs))
        return f"{100 * ok / len(rs):.1f} [{100 * lo:.1f}, {100 * hi:.1f}]"

    out = []
    for title, key, groups, wilson, name in (
        ("Per fault kind: success % [95 % Wilson]", "fault_kind", kinds, True, str),
        ("Per transport delay (every kind): success %", "delay", delays, False,
         lambda d: f"{d} ({10 * d} ms)"),
    ):  # fmt: skip
        out += [f"**{title}**", "", "| entry | " + " | ".join(name(g) for g in groups) + " |",
                "|---|" + "---|" * len(groups)]  # fmt: skip
        for n, rs in results.items():
            label = LABELS.get(n, n) + (" (floor, not ranked)" if n == entries.ORACLE else "")
            cells = [cell([r for r in rs if getattr(r, key) == g], wilson) for g in groups]
            out.append(f"| {label} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


#: The rows of the "which controller when" box: what one wants, the entries that qualify (by
#: kind of [`hsv_env.entries.ENTRIES`][hsv_env.entries.ENTRIES], or by name) and the severities that rank them.
CHOICE_ROWS: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("the lowest tracking error under a shift", ("learned", "sliding_mode"), ("moderate", "severe")),
    ("a model-based law, no network", ("sliding_mode",), ("moderate", "severe")),
    ("no shift expected", ("learned", "sliding_mode"), ("nominal",)),
    ("a learned policy with no model-based base", entries.BASE_FREE, ("moderate", "severe")),
)  # fmt: skip


def choice_markdown(rows: list[dict[str, Any]], reference: str = entries.REFERENCE) -> str:
    """The "which controller when" box of the README, from the public suite's paired rows (of
    [`hsv_env.analysis.statistics.paired_table`][hsv_env.analysis.statistics.paired_table], or parsed back from its table): per row of
    [`CHOICE_ROWS`][hsv_env.cli.bench.CHOICE_ROWS] the qualifying entry with the lowest mean over the ranking severities
    (means as printed, 4 digits), its figures, its verdicts against the reference and how it
    compares with the runner-up. Entries that fail an episode of those severities rank last."""
    by = {(r["entry"], r["severity"]): r for r in rows}
    names_ = list(dict.fromkeys(r["entry"] for r in rows))
    sevs = [s for s in ev.SEVERITIES if any(r["severity"] == s for r in rows)]

    def mean(n: str, s: str) -> float:
        return round(float(by[(n, s)]["mean"]), 4)

    def label(n: str) -> str:
        return LABELS.get(n, n)

    out = [
        "| you want | use | the figures |",
        "|---|---|---|",
    ]
    for want, kinds, rank in CHOICE_ROWS:
        pool = [n for n in names_ if n in kinds or entries.ENTRIES.get(n) is not None
                and entries.ENTRIES[n].kind in kinds]  # fmt: skip
        pool = [n for n in pool if all((n, s) in by for s in rank)]
        if not pool:
            continue
        key = {n: (any(by[(n, s)]["success_rate"] < 1 for s in rank),
                   sum(mean(n, s) for s in rank)) for n in pool}  # fmt: skip
        pool.sort(key=lambda n: key[n])
        best = pool[0]
        rates = sorted(
            {round(100 * by[(best, s)]["success_rate"], 1) for s in sevs if (best, s) in by}
        )
        succ = f"{rates[0]:.1f}" if len(rates) == 1 else f"{rates[0]:.1f}–{rates[-1]:.1f}"
        figs = " / ".join(f"{mean(best, s):.4f}" for s in rank) + " on " + " / ".join(rank)
        figs += f", {succ} % success"
        if best != reference:
            verdicts = {v: [s for s in rank if by[(best, s)]["verdict"] == v]
                        for v in ("better", "tie", "worse")}  # fmt: skip
            figs += f"; vs {label(reference)}: " + ", ".join(
                f"{v} on {' / '.join(ss)}" for v, ss in verdicts.items() if ss
            )
        if len(pool) > 1:
            second = pool[1]
            lower = [s for s in sevs if (second, s) in by and mean(best, s) < mean(second, s)]
            overlap = all(not st.separated(tuple(by[(best, s)]["mean_ci"]), tuple(by[(second, s)]["mean_ci"]))
                          for s in rank)  # fmt: skip
            figs += (f"; next `{second}` ({' / '.join(f'{mean(second, s):.4f}' for s in rank)}): "
                     f"lower mean on {len(lower)} of {len(sevs)} severities"
                     + (", intervals overlap" if overlap else ""))  # fmt: skip
        out.append(f"| {want} | `{best}` | {figs} |")
    return "\n".join(out) + "\n"


def summary_block(rows: list[dict[str, Any]], suite: str, episodes: int, conditions: str,
                  reference: str, cmd: str) -> str:  # fmt: skip
    """The compact results table ([`hsv_env.analysis.statistics.summary_markdown`][hsv_env.analysis.statistics.summary_markdown]) under its line."""
    return (
        f"Suite `{suite}` ({episodes} episodes, {conditions} conditions), every entry on the same "
        "episodes; per severity: success %, mean `rms_after_onset` (°/s) and the paired difference "
        f"to {LABELS.get(reference, reference)} with its verdict (better / worse: the 95 % "
        f"interval of the difference excludes zero; tie: it does not). Made by `{cmd}`.\n\n"
        + st.summary_markdown(rows, ev.SEVERITIES)
    )


def _parser() -> ArgumentParser:
    p = ArgumentParser(
        prog="python -m hsv_env.bench", description=__doc__.splitlines()[0],
        formatter_class=HelpFormatter,
    )  # fmt: skip
    p.add_argument("--suite", default="public",
                   help="packaged suite (public: realistic, the benchmark; ideal: the paper's setting; faults: actuator faults and delay; "
                        "attitude, attitude_faults: the attitude task, docs/attitude.md) "
                        "or a JSON path (default: public)")  # fmt: skip
    p.add_argument("--preset", choices=_core.PRESETS,
                   help="gain preset of the sliding-mode controllers (default: the suite's conditions)")  # fmt: skip
    p.add_argument("--env-kwargs", metavar="JSON",
                   help="HSVCentroid-v0 keywords as a JSON object, e.g. '{\"observe_shift\": true}' (default: none)")  # fmt: skip
    p.add_argument("--controllers", nargs="+", default=None, metavar="NAME",
                   help=f"controllers to evaluate, any of {', '.join(ALL_CONTROLLERS)}, space- or comma-separated "
                        f"(default: {' '.join(ALL_CONTROLLERS)}; the learned ones are skipped with a "
                        "note when the train extra is missing)")  # fmt: skip
    p.add_argument("--reference", default=entries.REFERENCE, metavar="NAME",
                   help=f"entry the paired differences are taken against (default: {entries.REFERENCE})")  # fmt: skip
    p.add_argument("--episodes", type=int, metavar="N",
                   help="at most N episodes per severity (default: every episode of the suite)")  # fmt: skip
    p.add_argument("--policy", action="append", default=[], metavar="SPEC",
                   help="a policy of one's own, flown beside the controllers as an entry labelled "
                        "with SPEC in the tables and result files: a training run dir, a model "
                        ".zip with its sidecar, or module:callable (a callable obs -> action, or "
                        "a class whose no-argument instance is one; the module importable from "
                        "the current directory) (repeatable; the learning curve is the first "
                        "run dir's)")  # fmt: skip
    p.add_argument("--out", default=default_out("bench"), type=Path, metavar="DIR",
                   help="output folder for results.*, episodes.csv and the figures")  # fmt: skip
    p.add_argument("--run-dir", type=Path, metavar="DIR",
                   help="a training run directory whose learning curve to plot "
                        "(default: the shipped policy's training metadata)")  # fmt: skip
    p.add_argument("--fly-oracle", action="store_true",
                   help="fly the oracle here instead of reading its results file (python -m hsv_env.oracle)")  # fmt: skip
    p.add_argument("--single", action="store_true",
                   help="run episodes one by one through the single env instead of the batch")  # fmt: skip
    p.add_argument("--track-episode", metavar="ID",
                   help="suite episode id for tracking.png (default: the first moderate one; on the faults suite the first stuck surface)")  # fmt: skip
    p.add_argument("--update-readme", type=Path, action="append", default=[], metavar="FILE",
                   help="paste the tables into this file (repeatable): the full paired tables between "
                        "<!-- bench:start --> and <!-- bench:end -->, the compact one between the "
                        "bench-summary markers, the \"which controller when\" box between the "
                        "bench-choice ones, each where its markers are (bench-ideal* for the ideal "
                        "suite, bench-faults for the faults suite)")  # fmt: skip
    return p


def _track_episode(a: argparse.Namespace, suite: dict[str, Any]) -> dict[str, Any]:
    """The episode of tracking.png: ``--track-episode``, else the first moderate one (on the
    faults suite the first stuck surface: the fault is what it shows)."""
    eps = suite["episodes"]
    if a.track_episode is not None:
        track = next((e for e in eps if e["id"] == a.track_episode), None)
        if track is None:
            raise UsageError(f"--track-episode: no episode {a.track_episode!r} in the suite")
        return track
    if suite.get("group_key") == "fault":
        return next((e for e in eps if e.get("fault") == "stuck"),
                    next((e for e in eps if e.get("fault", "none") != "none"), eps[0]))  # fmt: skip
    return next((e for e in eps if e["severity"] == "moderate"), eps[0])


def _readme_blocks(suite: dict[str, Any], conditions: str) -> tuple[str, tuple[str, ...]]:
    """The README block this suite's tables go to, and every marker name of it."""
    block = ("bench-faults" if suite.get("group_key") == "fault"
             else "bench-ideal" if conditions == "ideal" else "bench")  # fmt: skip
    if block == "bench-faults":
        return block, (block, f"{block}-success")
    return block, (block, f"{block}-summary", f"{block}-choice")


def _build(name: str, preset: str) -> Any:
    """The entry ``name``: one of the registry's, or a ``--policy`` path."""
    return entries.make(name, preset) if name in entries.NAMES else entries.resolve(name, preset)


def _entries_to_fly(a: argparse.Namespace, preset: str) -> tuple[list[str], dict[str, Any]]:
    """The entries in table order (the reference first when not named) and their policies;
    a learned entry whose extra is missing is skipped with a note unless named."""
    controllers = (
        names(a.controllers, "--controllers", ALL_CONTROLLERS)
        if a.controllers
        else list(ALL_CONTROLLERS)
    )
    for path in a.policy:
        if path in entries.NAMES:
            raise UsageError(f"--policy: {path!r} is an entry name; use --controllers {path}")
    if a.reference not in entries.NAMES:
        raise UsageError(f"--reference: {a.reference!r} is not one of {', '.join(entries.NAMES)}")
    if a.reference not in controllers:
        controllers.insert(0, a.reference)
    policies: dict[str, Any] = {}
    for name in controllers:
        try:
            policies[name] = _build(name, preset)
        except ModuleNotFoundError as e:
            if a.controllers is not None or name not in LEARNED:
                raise
            print(f"note: {name} skipped ({e})", file=sys.stderr)
    for path in a.policy:
        try:
            policies[path] = _build(path, preset)
        except (ValueError, OSError) as e:
            raise UsageError(f"--policy {path}: {e}") from None
    controllers = [n for n in [*controllers, *a.policy] if n in policies]
    if any(n in LEARNED for n in controllers) or a.policy:
        import torch

        # batched inference of small networks: one torch thread is ~10x faster than two that
        # contend with the Rust pool stepping the batch
        torch.set_num_threads(1)
    return controllers, policies


def _fly(
    a: argparse.Namespace,
    suite: dict[str, Any],
    controllers: list[str],
    policies: dict[str, Any],
    env_kwargs: dict[str, Any],
) -> tuple[dict[str, list[ev.EpisodeResult]], list[dict[str, Any]], dict[str, Any]]:
    """Every entry's results on the suite, the summary rows and the timing (the oracle's
    from its results file when that holds these episodes under this physics)."""
    results: dict[str, list[ev.EpisodeResult]] = {}
    rows: list[dict[str, Any]] = []
    timing: dict[str, Any] = {}
    for name in controllers:
        pol = policies[name]
        t0 = time.perf_counter()
        shipped = None
        if name == entries.ORACLE and not a.fly_oracle and not env_kwargs:
            # the floor's results file (python -m hsv_env.oracle), when it holds these episodes
            # under this physics; else the oracle flies them here
            shipped = oracle_results.load(suite)
        res = (
            shipped
            if shipped is not None
            else ev.run_suite(pol, suite, batched=not a.single, env_kwargs=env_kwargs)
        )
        dt = time.perf_counter() - t0
        mode = "results file" if shipped is not None else "single" if a.single else "batched"
        timing[name] = {"episodes": len(res), "seconds": dt, "episodes_per_s": len(res) / dt,
                        "mode": mode}  # fmt: skip
        results[name] = res
        rows += ev.summarize(res, LABELS.get(name, name))
        print(f"{LABELS.get(name, name)}: {len(res)} episodes in {dt:.1f} s", file=sys.stderr)
    return results, rows, timing


def _heading(name: str, n: int, conditions: str, preset: str, reference: str, from_file: bool,
             cmd: str) -> str:  # fmt: skip
    """The paragraph above the paired tables: what was flown, the statistics, the command."""
    return (
        f"Suite `{name}` ({n} episodes, {conditions} conditions; sliding-mode gains: "
        f"`{preset}` preset), every entry on the same episodes. `rms_after_onset` in °/s; "
        "95 % intervals: Wilson for success, percentile bootstrap otherwise; verdict: the paired "
        f"interval against {LABELS.get(reference, reference)} excludes zero (better / worse) "
        "or not (tie); excess: the paired difference to the oracle (the planner with privileged "
        "information, docs/benchmark.md §4), which is listed, never ranked"
        + (
            " (its results: `python -m hsv_env.oracle --suite " + str(name) + "`)"
            if from_file
            else ""
        )
        + ". Made by `"
        + cmd
        + "`.\n\n"
    )


def _write_outputs(
    a: argparse.Namespace,
    suite: dict[str, Any],
    results: dict[str, list[ev.EpisodeResult]],
    rows: list[dict[str, Any]],
    paired: list[dict[str, Any]],
    floor: str | None,
    timing: dict[str, Any],
    texts: dict[Path, str],
    generated: dict[str, str],
    md: str,
    paired_md: str,
    meta: dict[str, Any],
) -> None:
    """Every result file and figure of the bench, together or not at all (``meta``: the
    suite's name, conditions, preset, the figures' title and note, the tracked episode, its
    histories and the entries flown)."""
    name, title, note, track = meta["name"], meta["title"], meta["note"], meta["track"]
    controllers = meta["controllers"]
    with Outputs() as out:  # the files appear together, or not at all
        o = a.out
        out.path(o / "results.md").write_text(md)
        out.path(o / "paired.md").write_text(paired_md)
        flat = [{k: (list(v) if isinstance(v, tuple) else v) for k, v in r.items()} for r in paired]
        out.path(o / "paired.json").write_text(json.dumps(flat, indent=1))
        _write_rows([{k: (json.dumps(v) if isinstance(v, list) else v) for k, v in r.items()} for r in flat],
                    out.path(o / "paired.csv"))  # fmt: skip
        by_fault = suite.get("group_key") == "fault"  # the faults suite: panels per fault kind
        panels = list(_core.FAULT_KINDS) if by_fault else list(ev.SEVERITIES)
        figures.performance_profile(results, out.path(o / "performance_profile.png"), panels,
                                    f"Performance profile, {title}", note=note,
                                    group="fault_kind" if by_fault else "severity")  # fmt: skip
        paired_rows = (
            ev.paired_groups(results, a.reference, floor, "fault")[0][4] if by_fault else paired
        )
        for r in paired_rows:
            r.setdefault("label", LABELS.get(r["entry"], r["entry"]))
        figures.paired_difference_plot(paired_rows, out.path(o / "paired_difference.png"), panels,
                                       f"Paired difference to {LABELS.get(a.reference, a.reference)}"
                                       + (" (on the episodes both fly)" if by_fault else "") + f", {title}",
                                       note=note, group="fault" if by_fault else "severity")  # fmt: skip
        _write_rows(rows, out.path(o / "results.csv"))
        out.path(o / "results.json").write_text(json.dumps(rows, indent=1))
        # what each entry is: one of the registry's, or a --policy path as given
        kinds = {LABELS.get(n, n): ("policy" if n in a.policy else "entry") for n in controllers}
        out.path(o / "entries.json").write_text(json.dumps(
            {"suite": name, "conditions": meta["conditions"], "preset": meta["preset"],
             "entries": kinds, "policies": list(a.policy)}, indent=1))  # fmt: skip
        _write_rows(_episode_rows(results), out.path(o / "episodes.csv"))
        out.path(o / "timing.json").write_text(json.dumps(timing, indent=1))
        figures.boxplot(results, out.path(o / "rms_boxplot.png"), panels,
                        "fault_kind" if by_fault else "severity")  # fmt: skip
        fault_text = figures.describe_fault(track["options"])
        tracking_plot(
            meta["histories"], out.path(o / "tracking.png"),
            f"Tracking, episode {track['id']}" + (f": {fault_text}" if fault_text else ""),
            figures.onset_of(track["options"]), figures.fault_of(track["options"]),
        )  # fmt: skip
        # one's own policy's training run: a run dir, or the dir of a run's model .zip
        runs = [d for d in (Path(q) if Path(q).is_dir() else Path(q).parent for q in a.policy)
                if (d / "metadata.json").is_file()]  # fmt: skip
        if a.run_dir is not None or runs:  # the run one names, else one's own policy's run
            learning_curve(a.run_dir or runs[0], out.path(o / "learning_curve.png"))
        elif "ppo" in controllers:
            learning_curve(_files() / f"{POLICY_NAME}.json", out.path(o / "learning_curve.png"))
        for path, text in texts.items():
            out.path(path).write_text(paste(text, generated))


def _main(argv: list[str] | None = None) -> int:
    a = _parser().parse_args(argv)

    # -- every user error is found here, before anything is computed or written
    if a.episodes is not None and a.episodes < 1:
        raise UsageError(f"--episodes: must be >= 1, got {a.episodes}")
    suite = ev.load_suite(a.suite)
    if a.episodes is not None:
        suite = ev.select(suite, per_severity=a.episodes)
    if suite.get("env_id") == ev.ATTITUDE_ENV_ID:  # the attitude task (docs/attitude.md)
        return run_attitude(a, suite, argv)
    try:
        env_kwargs = _env_kwargs(a.env_kwargs)
    except ValueError as e:
        raise UsageError(f"--env-kwargs: {e}") from e
    conditions = suite.get("conditions", "realistic")
    preset = a.preset or ("ideal" if conditions == "ideal" else "realistic")
    eps = suite["episodes"]
    track = _track_episode(a, suite)
    block, blocks = _readme_blocks(suite, conditions)
    texts = marked_files(a.update_readme, blocks)
    controllers, policies = _entries_to_fly(a, preset)

    print(f"suite {suite.get('name', a.suite)} ({conditions} conditions), "
          f"sliding-mode preset {preset}", file=sys.stderr)  # fmt: skip
    results, rows, timing = _fly(a, suite, controllers, policies, env_kwargs)
    name = suite.get("name", a.suite)
    floor = entries.ORACLE if entries.ORACLE in results else None
    paired = st.paired_table(results, a.reference, floor, "rms_after_onset", ev.SEVERITIES)
    for r in paired:
        r["label"] = LABELS.get(r["entry"], r["entry"])
    cmd = "python -m hsv_env.bench " + " ".join(argv if argv is not None else sys.argv[1:])
    from_file = timing.get(entries.ORACLE, {}).get("mode") == "results file"
    head = _heading(name, len(eps), conditions, preset, a.reference, from_file, cmd.strip())
    if suite.get("group_key") == "fault":
        paired_md = head + fault_tables(results, eps, a.reference, floor)
    else:
        paired_md = head + st.paired_markdown(paired, ev.SEVERITIES)
    summary_md = summary_block(paired, name, len(eps), conditions, a.reference, cmd.strip())
    generated = {block: paired_md}
    if block == "bench-faults":
        generated[f"{block}-success"] = head + fault_success_markdown(results)
    else:
        generated[f"{block}-summary"] = summary_md
        generated[f"{block}-choice"] = choice_markdown(paired, a.reference)
    md = (
        paired_md
        + "\n**All metrics** (per entry, unpaired; intervals of the mean and IQM)\n"
        + ev.to_markdown(rows)
    )
    hist = {
        n: ev.run_episode(_build(n, preset), track, env_kwargs, record=True) for n in controllers
    }
    meta = {"name": name, "conditions": conditions, "preset": preset, "track": track,
            "title": f"suite {name}: {len(eps)} episodes, {conditions} conditions, {preset} gains",
            "note": f"{cmd.strip()} on {ev.cpu_model()}", "histories": hist,
            "controllers": controllers}  # fmt: skip
    _write_outputs(a, suite, results, rows, paired, floor, timing, texts, generated, md, paired_md,
                   meta)  # fmt: skip
    print(md)
    print(f"wrote {a.out}/paired.md, paired.csv, paired.json, results.md, results.csv, results.json, "
          "entries.json, episodes.csv, performance_profile.png, paired_difference.png, rms_boxplot.png, tracking.png",
          file=sys.stderr)  # fmt: skip
    return 0


# --------------------------------------------------------------------------- the attitude suites
# The attitude suites of ``python -m hsv_env.bench`` (docs/attitude.md): ``--suite attitude``
# (250 episodes per severity) and ``--suite attitude_faults`` (250 per fault kind), flown on
# HSVCentroidAttitude-v0.
#
# Every entry of ``hsv_env.entries.ATTITUDE_DEFAULT`` flies the suite batched on the Rust
# vector env (``--controllers`` picks some): the learned policies of the attitude task
# (``entries.ATTITUDE_LEARNED``), the two-loop controllers, ``attitude_p:mpc`` (the
# planner on the nominal model under the proportional outer loop) and ``oracle`` (the planner on
# the true plant and the angle objective, the floor whose excess column the tables fill; the
# two planners cost milliseconds per control step where a two-loop entry costs microseconds). The paired
# tables are those of docs/benchmark.md §4 on ``angle_rms_after_onset`` (the weighted angle error
# after the onset, degrees), against TSMC two-loop (``attitude:tsmc``) unless ``--reference``
# names another two-loop entry: per severity on ``attitude``; on ``attitude_faults`` per fault
# kind, per faulty surface and per delay, success first, then the paired metric combined and per
# axis (α, β, μ) over the episodes both entries fly. Writes ``paired.md``,
# ``results.md``, ``results.csv``, ``episodes.csv``, ``timing.json`` and, on ``attitude``, the
# ``performance_profile.png`` and ``paired_difference.png`` figures to ``--out`` (``--policy
# PATH``: a policy trained on the attitude task flies beside them, labelled with its path), and with
# ``--update-readme FILE`` pastes the paired tables between the ``bench-attitude`` (or
# ``bench-attitude-faults``) markers of FILE.

#: What the attitude suites may fly, and fly by default: the attitude task's learned policies,
#: the two-loop entries, the planner's and the oracle.
ATTITUDE_ALL_CONTROLLERS: tuple[str, ...] = entries.ATTITUDE_DEFAULT
#: The combined metric and its axes (docs/attitude.md).
ATTITUDE_METRIC = "angle_rms_after_onset"
ATTITUDE_AXES: tuple[str, ...] = tuple(f"{ATTITUDE_METRIC}_{a}" for a in ("alpha", "beta", "mu"))
#: The unit of the tables' metric.
ATTITUDE_UNIT = "° (weighted: 1, 4, 0.25 for α, β, μ)"


def _attitude_heading(unit: str, flown: bool):
    def heading(g: Any, rs: Any) -> str:
        ref = next((r for r in rs if r.get("reference")), rs[0])
        pairs = "episodes both the entry and the reference fly" if flown else "paired episodes"
        return (f"**{g}** ({ref['episodes']} episodes; {ref['metric']} in {unit}; {pairs}; "
                f"reference {ref.get('label', ref['entry'])})")  # fmt: skip

    return heading


def _attitude_axis_column(axis: str) -> st.Column:
    name = axis.rsplit("_", 1)[-1]
    return (f"Δ {name} [95 % CI]",
            lambda r: "–" if r.get("reference") else st.fmt_ci(r[f"diff_{axis}"], r[f"diff_{axis}_ci"], 4,
                                                                 signed=True))  # fmt: skip


#: The faults columns of ``hsv_env.analysis.statistics.FLOWN_PAIRED_COLUMNS``, with the angle axes.
ATTITUDE_FLOWN_COLUMNS: tuple[st.Column, ...] = tuple(
    c for c in st.FLOWN_PAIRED_COLUMNS if not c[0].startswith("Δ ")
)[:5] + tuple(_attitude_axis_column(a) for a in ATTITUDE_AXES) + tuple(
    c for c in st.FLOWN_PAIRED_COLUMNS if not c[0].startswith("Δ ")
)[5:]  # fmt: skip


def _attitude_by(results: dict[str, list[ev.EpisodeResult]]) -> dict[str, list[dict[str, Any]]]:
    return {
        n: [{"id": r.id, "severity": r.severity, "fault": r.fault_kind, "surface": r.fault_surface,
             "delay": r.delay, "success": r.success, "metrics": r.metrics} for r in rs]
        for n, rs in results.items()
    }  # fmt: skip


def attitude_tables(
    results: dict[str, list[ev.EpisodeResult]], reference: str, faults: bool
) -> str:
    """The paired tables: per severity, or per fault kind, surface and delay (``faults``)."""
    floor = entries.ORACLE if entries.ORACLE in results else None
    by = _attitude_by(results)
    if not faults:
        rows = st.paired_table(by, reference, floor, ATTITUDE_METRIC, ev.SEVERITIES)
        for r in rows:
            r["label"] = LABELS.get(r["entry"], r["entry"])
        return st.markdown(rows, st.PAIRED_COLUMNS, "severity", ev.SEVERITIES,
                           _attitude_heading(ATTITUDE_UNIT, False))  # fmt: skip
    ref = results[reference]
    kinds = [k for k in _core.FAULT_KINDS if any(r.fault_kind == k for r in ref)]
    delays = sorted({r.delay for r in ref})
    out = []
    for key, groups, title in (
        ("fault", kinds, "Per fault kind"),
        ("surface", list(_core.SURFACES), "Per faulty surface (episodes with a fault)"),
        ("delay", delays, "Per transport delay (control steps of 10 ms, every kind)"),
    ):
        rows = st.paired_table(by, reference, floor, ATTITUDE_METRIC, groups, group_key=key,
                               flown_pairs=True, axes=ATTITUDE_AXES)  # fmt: skip
        for r in rows:
            r["label"] = LABELS.get(r["entry"], r["entry"])
        out.append(f"**{title}**\n\n" + st.markdown(rows, ATTITUDE_FLOWN_COLUMNS, key, groups,
                                                      _attitude_heading(ATTITUDE_UNIT, True)))  # fmt: skip
    return "\n".join(out)


def _attitude_entries(a: argparse.Namespace) -> tuple[list[str], str, dict[str, Any]]:
    """The two-loop entries an attitude suite flies (the reference first), the
    reference, and the ``--policy`` policies (trained on the attitude task) by path."""
    controllers = (
        names(a.controllers, "--controllers", ATTITUDE_ALL_CONTROLLERS)
        if a.controllers
        else list(ATTITUDE_ALL_CONTROLLERS)
    )
    reference = ATTITUDE_REFERENCE if a.reference == entries.REFERENCE else a.reference
    if reference not in ATTITUDE_NAMES:
        raise UsageError(f"--reference: {reference!r} is not one of {', '.join(ATTITUDE_NAMES)}")
    controllers = [reference, *(c for c in controllers if c != reference)]  # the reference first
    learned: dict[str, Any] = {}
    for path in a.policy:  # a policy trained on the attitude task, an entry labelled by its path
        try:
            learned[path] = load(path)
        except (ValueError, OSError) as e:
            raise UsageError(f"--policy {path}: {e}") from None
    if learned or any(n in entries.ATTITUDE_LEARNED for n in controllers):
        import torch

        torch.set_num_threads(1)
    return controllers, reference, learned


def run_attitude(a: argparse.Namespace, suite: dict[str, Any], argv: list[str] | None) -> int:
    """Flies an attitude suite with the parsed ``python -m hsv_env.bench`` arguments ``a``."""
    faults = suite.get("group_key") == "fault"
    block = "bench-attitude-faults" if faults else "bench-attitude"
    texts = marked_files(a.update_readme, (block,))
    controllers, reference, learned = _attitude_entries(a)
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
        f"`{preset}` gains), every entry on the same episodes. `{ATTITUDE_METRIC}` in {ATTITUDE_UNIT}; 95 % "
        "intervals: Wilson for success, percentile bootstrap otherwise; verdict: the paired "
        f"interval against {LABELS.get(reference, reference)} excludes zero (better / worse) or "
        f"not (tie). Made by `{cmd.strip()}` on {ev.cpu_model()}.\n\n"
    )
    paired_md = head + attitude_tables(results, reference, faults)
    md = paired_md + "\n**All metrics** (per entry, unpaired)\n" + ev.to_markdown(rows)
    with Outputs() as out:
        o = a.out
        out.path(o / "paired.md").write_text(paired_md)
        out.path(o / "results.md").write_text(md)
        _write_rows(rows, out.path(o / "results.csv"))
        out.path(o / "results.json").write_text(json.dumps(rows, indent=1, default=float))
        _write_rows(_episode_rows(results), out.path(o / "episodes.csv"))
        out.path(o / "timing.json").write_text(json.dumps(timing, indent=1))
        if not faults:  # the figures of docs/benchmark.md §4, per severity
            title = f"suite {name}: {len(eps)} episodes, attitude task"
            note = f"{cmd.strip()} on {ev.cpu_model()}"
            figures.performance_profile(results, out.path(o / "performance_profile.png"),
                                        ev.SEVERITIES, f"Performance profile, {title}", ATTITUDE_METRIC,
                                        note=note, unit="° weighted")  # fmt: skip
            rows_p = st.paired_table(
                _attitude_by(results), reference, None, ATTITUDE_METRIC, ev.SEVERITIES
            )
            for r in rows_p:
                r["label"] = LABELS.get(r["entry"], r["entry"])
            figures.paired_difference_plot(rows_p, out.path(o / "paired_difference.png"),
                                           ev.SEVERITIES,
                                           f"Paired difference to {LABELS.get(reference, reference)}, {title}",
                                           note=note, unit="° weighted")  # fmt: skip
        for path, text in texts.items():
            out.path(path).write_text(paste(text, {block: paired_md}))
    print(md)
    means = {
        n: float(np.mean([r.metrics[ATTITUDE_METRIC] for r in rs])) for n, rs in results.items()
    }
    print(f"wrote {a.out}/paired.md, results.md, results.csv, results.json, episodes.csv, "
          f"timing.json; mean {ATTITUDE_METRIC}: {json.dumps(means)}", file=sys.stderr)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
