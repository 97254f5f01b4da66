"""Scoring policies on the benchmark's suites: the suite tables, the scoring of trained models,
the tracking CSV and the one-call paired comparison ([`compare`][hsv_env.evaluation.compare]).

The metrics and the runners are [`hsv_env.rollout`][hsv_env.rollout]'s (re-exported here, so
``hsv_env.evaluation.run_suite``, ``EpisodeResult`` and the rest keep their names). A suite
result gives, per severity, the success rate and, for every metric, the mean, the IQM
and the 95th percentile with 95 % bootstrap intervals of the mean and the IQM
([`hsv_env.analysis.statistics`][hsv_env.analysis.statistics], docs/benchmark.md §4); failed episodes keep their metrics over the
steps flown.
"""

from __future__ import annotations

import csv
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core, entries
from . import oracle_results as orr
from .analysis import statistics as st
from .analysis.statistics import (
    ATTITUDE_SUMMARY_COLUMNS,
    SUMMARY_COLUMNS,
    fmt_ci,
    group_table,
    markdown,
)
from .controllers import TrimHold
from .envs import HSVCentroidEnv
from .errors import InvalidInputError
from .options import SEVERITIES
from .policies import load
from .rollout import (
    ANGLE_ERROR_WEIGHTS,
    ATTITUDE_ENV_ID,
    ATTITUDE_METRICS,
    DT,
    FAULT_FIELDS,
    METRICS,
    TERMINATION_REASONS,
    EpisodeResult,
    attitude_episode_metrics,
    check_suite,
    cpu_model,
    episode_metrics,
    episode_steps,
    fault_fields,
    is_attitude,
    load_suite,
    run_batched,
    run_episode,
    run_suite,
    select,
)
from .suites import check_per_group


# --------------------------------------------------------------------------- tables
def summarize(results: Sequence[EpisodeResult], controller: str = "policy") -> list[dict[str, Any]]:
    """One row per severity: the success rate and, for every metric ``m``, ``m_mean``,
    ``m_mean_ci_low``/``_high``, ``m_iqm``, ``m_iqm_ci_low``/``_high`` and ``m_p95``
    ([`hsv_env.analysis.statistics.group_table`][hsv_env.analysis.statistics.group_table]; results with a ``run`` attribute from several
    training seeds get the intervals of [`hsv_env.analysis.statistics.runs_episodes_ci`][hsv_env.analysis.statistics.runs_episodes_ci])."""
    rs = list(results)
    attitude = bool(rs) and "angle_rms_after_onset" in rs[0].metrics
    metrics = ATTITUDE_METRICS if attitude else METRICS
    return group_table(rs, metrics, SEVERITIES, controller=controller)


def to_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """A markdown table per severity ([`hsv_env.analysis.statistics.markdown`][hsv_env.analysis.statistics.markdown], the one formatter,
    with `SUMMARY_COLUMNS`): success, ``rms_after_onset`` (mean and IQM with 95 %
    bootstrap intervals, p95), the whole-episode RMS and its per-axis means, the peak q error
    after the onset, control variation, saturation."""
    attitude = bool(rows) and "angle_rms_after_onset_mean" in rows[0]
    columns = ATTITUDE_SUMMARY_COLUMNS if attitude else SUMMARY_COLUMNS
    return "\n" + markdown(rows, columns, "severity", SEVERITIES)


# --------------------------------------------------------------------------- scoring trained models
#: Seeds of ``--unseen`` episodes: ``UNSEEN_SEED_BASE + 1000·severity_index + k``, disjoint from
#: every shipped suite and from training validation.
UNSEEN_SEED_BASE = 700_000
#: training env arguments a model is evaluated under by default: those that change what the
#: policy observes or how the vehicle is simulated (``task``: the rate or the attitude task),
#: and that a suite's episode options cannot express. Everything else (severity and reward weights, model-error ranges, the retired
#: ``randomize_initial``, ``obs_noise`` used as training-time noise augmentation) shaped the
#: training distribution only; the suite's options fix every drawn quantity.
STRUCTURAL_KEYS = ("observe_shift", "substeps", "kappa", "task")


def evaluation_env_kwargs(train_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The env arguments to evaluate a model under: the structural part of its training ones."""
    return {k: v for k, v in (train_kwargs or {}).items() if k in STRUCTURAL_KEYS}


def distribution_env_kwargs(train_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The env arguments that draw episodes like training did (for ``--unseen``), less the
    severity mix (each severity is drawn separately) and retired arguments."""
    drop = ("severity", "severity_weights", "reward_weights", "randomize_initial")
    return {k: v for k, v in (train_kwargs or {}).items() if k not in drop}


def draw_suite(
    env_kwargs: dict[str, Any] | None, per_severity: int, seed_base: int, name: str = "drawn"
) -> dict[str, Any]:
    """A suite of ``per_severity`` episodes per severity drawn from the env with these arguments
    (the severities of positive weight in ``severity_weights``, when it is given); episode k of
    severity j uses seed ``seed_base + 1000·j + k`` (fully resolved options stored)."""
    check_per_group(per_severity)
    kw = distribution_env_kwargs(env_kwargs)
    weights = (env_kwargs or {}).get("severity_weights") or {}
    episodes = []
    for j, sev in enumerate(SEVERITIES):
        if weights and not weights.get(sev, 0.0) > 0.0:
            continue  # a severity the distribution never draws (the faults env: no nominal)
        env = HSVCentroidEnv(severity=sev, **kw)
        for k in range(int(per_severity)):
            seed = int(seed_base) + 1000 * j + k
            _, info = env.reset(seed=seed)
            episodes.append(
                {"id": f"{sev}-{k:03d}", "severity": sev, "seed": seed, "options": info["scenario"]}
            )
    return {"name": name, "version": 1, "env_id": "HSVCentroid-v0", "episode_steps": _core.MAX_EPISODE_STEPS,
            "generator": f"hsv_env.evaluation.draw_suite(seed_base={seed_base})", "episodes": episodes}  # fmt: skip


def _describe(matrix: np.ndarray) -> dict[str, Any]:
    """mean/IQM/p95 and 95 % intervals (over episodes, every run kept, when there are several runs)."""
    return st.describe(matrix if matrix.shape[0] > 1 else matrix[0])


def pooled_rows(runs: Sequence[Sequence[EpisodeResult]], label: str) -> list[dict[str, Any]]:
    """One row per severity over runs × episodes: success, and every metric's statistics."""
    rows = []
    metrics = list(runs[0][0].metrics)
    for sev in SEVERITIES:
        per_run = [[r for r in rs if r.severity == sev] for rs in runs]
        if not per_run[0]:
            continue
        ids = [r.id for r in per_run[0]]
        if any([r.id for r in rs] != ids for rs in per_run):
            raise ValueError("runs were evaluated on different episodes")
        succ = np.array([[float(r.success) for r in rs] for rs in per_run])
        row: dict[str, Any] = {"controller": label, "severity": sev, "runs": len(runs),
                               "episodes": len(ids)}  # fmt: skip
        d = _describe(succ)
        row["success_rate"] = d["mean"]
        row["success_rate_ci"] = list(d["mean_ci"])
        for m in metrics:
            mat = np.array([[r.metrics[m] for r in rs] for rs in per_run], dtype=np.float64)
            nan = np.isnan(mat)
            if nan.all():  # undefined for every episode (rms_after_onset without an onset)
                d = {"mean": float("nan"), "iqm": float("nan"), "p95": float("nan"),
                     "mean_ci": (float("nan"),) * 2, "iqm_ci": (float("nan"),) * 2}  # fmt: skip
            elif nan.any():  # defined for some episodes: one pooled sample of those
                d = _describe(mat[~nan][None, :])
            else:
                d = _describe(mat)
            row[f"{m}_mean"] = d["mean"]
            row[f"{m}_mean_ci"] = list(d["mean_ci"])
            row[f"{m}_iqm"] = d["iqm"]
            row[f"{m}_iqm_ci"] = list(d["iqm_ci"])
            row[f"{m}_p95"] = d["p95"]
        rows.append(row)
    return rows


def _pooled_ci(r: dict[str, Any], key: str, stat: str) -> str:
    return fmt_ci(r[f"{key}_{stat}"], r[f"{key}_{stat}_ci"], 4)


def pooled_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """A markdown table of [`pooled_rows`][hsv_env.evaluation.pooled_rows] (the one formatter,
    [`hsv_env.analysis.statistics.markdown`][hsv_env.analysis.statistics.markdown]): success, the RMS after the onset (mean and IQM with 95 %
    intervals, p95) and the control variation."""
    key = "rms_after_onset" if rows and "rms_after_onset_mean" in rows[0] else "rms"
    columns = (
        ("controller", lambda r: str(r["controller"])),
        ("severity", lambda r: str(r["severity"])),
        ("runs × episodes", lambda r: f"{r['runs']} × {r['episodes']}"),
        ("success %", lambda r: f"{100 * r['success_rate']:.0f}"),
        (f"{key} mean [95 % CI] (°/s)", lambda r: _pooled_ci(r, key, "mean")),
        ("IQM [95 % CI]", lambda r: _pooled_ci(r, key, "iqm")),
        ("p95", lambda r: f"{r[f'{key}_p95']:.4f}"),
        ("control variation (°/step)", lambda r: f"{r['control_variation_mean']:.3f}"),
    )  # fmt: skip
    return markdown(rows, columns, group_key=None)


def evaluate_policies(
    targets: Sequence[str | Path],
    suite: str | Path | dict = "public",
    env_kwargs: dict[str, Any] | None = None,
    episodes: int | None = None,
    unseen: int | None = None,
    label: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> tuple[list[dict[str, Any]], list[list[EpisodeResult]]]:
    """Scores each target on the same episodes; returns pooled rows and per-target results.
    Inference runs on one torch thread meanwhile (restored after); ``progress`` receives a line
    before and after each target (``"[1/3] runs/a: 1000 episodes ..."``)."""
    if not targets:
        raise ValueError("targets: give at least one run directory, model zip or policy name")
    policies = [load(t) for t in targets]
    kw = evaluation_env_kwargs(policies[0].env_kwargs) if env_kwargs is None else dict(env_kwargs)
    if unseen is not None:
        check_per_group(unseen, "unseen")
        s = draw_suite(policies[0].env_kwargs if env_kwargs is None else env_kwargs, unseen,
                       UNSEEN_SEED_BASE, name="unseen")  # fmt: skip
    else:
        s = load_suite(suite)
    if episodes is not None:
        if episodes < 1:
            raise ValueError(f"episodes: must be >= 1, got {episodes}")
        s = select(s, per_severity=episodes)
    say = progress or (lambda line: None)
    results = []
    with _one_torch_thread():
        for i, (t, p) in enumerate(zip(targets, policies, strict=True), start=1):
            say(
                f"[{i}/{len(targets)}] {t}: {len(s['episodes'])} episodes of {s.get('name', 'suite')} ..."
            )
            t0 = time.perf_counter()
            results.append(run_suite(p, s, batched=True, env_kwargs=kw))
            ok = sum(r.success for r in results[-1])
            say(f"[{i}/{len(targets)}] {t}: done in {time.perf_counter() - t0:.1f} s, "
                f"{ok} of {len(results[-1])} flown")  # fmt: skip
    name = label or (Path(str(targets[0])).name if len(targets) == 1 else "pooled")
    return pooled_rows(results, name), results


# --------------------------------------------------------------------------- tracking CSV
#: Columns of a recorded episode's tracking CSV (``python -m hsv_env.scenario --csv``,
#: ``python -m hsv_env.compare``'s CSV), SI units.
TRACKING_COLUMNS: tuple[str, ...] = (
    "controller", "t", "p", "q", "r", "p_ref", "q_ref", "r_ref", "da", "de", "dr",
    "e_p", "e_q", "e_r", "dx", "dy", "dz",
)  # fmt: skip


def tracking_rows(histories: Mapping[str, Any]) -> list[list[Any]]:
    """Rows of `TRACKING_COLUMNS` for recorded episode results (SI units)."""
    rows: list[list[Any]] = []
    for name, res in histories.items():
        tr = res.trajectory
        cmd = tr["action"] * np.radians(20.0)
        err = tr["rate"] - tr["rate_ref"]
        for k in range(len(tr["t"])):
            rows.append([
                name, float(tr["t"][k]), *tr["rate"][k].tolist(), *tr["rate_ref"][k].tolist(),
                *cmd[k].tolist(), *err[k].tolist(), *tr["shift"][k].tolist(),
            ])  # fmt: skip
    return rows


def write_tracking_csv(histories: Mapping[str, Any], path: str | Path) -> None:
    """Writes [`tracking_rows`][hsv_env.evaluation.tracking_rows] with a header of `TRACKING_COLUMNS`."""
    with Path(path).open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(TRACKING_COLUMNS)
        w.writerows(tracking_rows(histories))


# --------------------------------------------------------------------------- one call to compare
#: The groups of a paired comparison per suite kind: by shift severity, or, on a suite grouped by
#: fault (``faults``), by fault kind, by faulty surface and by transport delay (the bench's tables).
PAIRED_GROUPINGS: dict[str, tuple[str, ...]] = {
    "severity": ("severity",),
    "fault": ("fault", "surface", "delay"),
}

#: The delays of the faults tables' per-delay groups (docs/benchmark.md §3.2: 0…4 control steps).
FAULT_DELAYS: tuple[int, ...] = (0, 1, 2, 3, 4)


def paired_groups(
    results: Mapping[str, Sequence[EpisodeResult]],
    reference: str,
    floor: str | None = None,
    by: str = "severity",
) -> list[tuple[str, str, list[Any], dict[Any, str] | None, list[dict[str, Any]]]]:
    """The bench's paired tables of ``results`` (entry name → its results on the same episodes)
    against ``reference``, with the excess over ``floor``: ``by="severity"``, one table per shift
    severity ([`hsv_env.analysis.statistics.paired_table`][hsv_env.analysis.statistics.paired_table]); ``by="fault"`` (the ``faults`` suite,
    docs/benchmark.md §3.2), per fault kind, per faulty surface (episodes with a fault) and per
    transport delay, paired over the episodes both entries fly, per axis too. Returns, per
    table, ``(group key, title, groups, group labels, rows)``; every row names its group key in
    ``"by"``."""
    if reference not in results:
        raise InvalidInputError(
            f"reference: {reference!r} is not an entry (entries: {', '.join(results)})"
        )
    if by not in PAIRED_GROUPINGS:
        raise InvalidInputError(f"by: {by!r} is not one of {', '.join(PAIRED_GROUPINGS)}")
    out: list[tuple[str, str, list[Any], dict[Any, str] | None, list[dict[str, Any]]]] = []
    if by == "severity":
        rows = st.paired_table(results, reference, floor, "rms_after_onset", SEVERITIES)
        for r in rows:
            r["by"] = "severity"
        return [("severity", "Per shift severity", list(SEVERITIES), None, rows)]
    recs = {
        n: [{"id": r.id, "fault": r.fault_kind, "surface": r.fault_surface, "delay": r.delay,
             "success": r.success, "metrics": r.metrics} for r in rs]
        for n, rs in results.items()
    }  # fmt: skip
    ref = results[reference]
    kinds = [k for k in _core.FAULT_KINDS if any(r.fault_kind == k for r in ref)]
    delays = sorted(set(FAULT_DELAYS) | {r.delay for r in ref})
    for key, groups, title, labels in (
        ("fault", kinds, "Per fault kind", None),
        ("surface", list(_core.SURFACES), "Per faulty surface (episodes with a fault)", None),
        ("delay", delays, "Per transport delay (every kind)",
         {d: f"delay {d} ({d * 10} ms)" for d in delays}),
    ):  # fmt: skip
        rows = st.paired_table(recs, reference, floor, "rms_after_onset", groups, group_key=key,
                               flown_pairs=True, axes=st.AFTER_ONSET_AXES)  # fmt: skip
        for r in rows:
            r["by"] = key
        out.append((key, title, list(groups), labels, rows))
    return out


@dataclass
class Comparison:
    """What [`compare`][hsv_env.evaluation.compare] returns: the paired rows (``rows``, each naming its group key in
    ``"by"`` and its entry in ``"entry"``, its display name in ``"label"``), per table
    (``tables``: group key, title, groups, group labels, rows), and every entry's episode
    results (``results``). ``str()`` and [`markdown`][hsv_env.evaluation.Comparison.markdown] give the bench's tables."""

    suite: str
    reference: str
    floor: str | None
    tables: list[tuple[str, str, list[Any], dict[Any, str] | None, list[dict[str, Any]]]]
    results: dict[str, list[EpisodeResult]] = field(repr=False)

    @property
    def rows(self) -> list[dict[str, Any]]:
        return [r for t in self.tables for r in t[4]]

    def table(self, by: str) -> list[dict[str, Any]]:
        """The rows of one grouping (``"severity"``; ``"fault"``, ``"surface"``, ``"delay"``)."""
        for key, _, _, _, rows in self.tables:
            if key == by:
                return rows
        raise InvalidInputError(
            f"by: {by!r} is not a grouping of this comparison ({', '.join(t[0] for t in self.tables)})"
        )

    def row(self, entry: str, group: Any, by: str | None = None) -> dict[str, Any]:
        """The row of ``entry`` (its name or label) in ``group`` (of grouping ``by``, default
        the first)."""
        for r in self.table(by or self.tables[0][0]):
            if entry in (r["entry"], r.get("label")) and r[r["by"]] == group:
                return r
        raise InvalidInputError(f"row: no row of {entry!r} in group {group!r}")

    def markdown(self) -> str:
        """The paired tables (`hsv_env.analysis.statistics.PAIRED_COLUMNS` per severity, or
        `hsv_env.analysis.statistics.FLOWN_PAIRED_COLUMNS` per fault kind, surface and delay)."""
        if [t[0] for t in self.tables] == ["severity"]:
            return st.paired_markdown(self.tables[0][4], SEVERITIES)
        return "\n".join(
            f"**{title}**\n\n" + st.flown_paired_markdown(rows, groups, key, labels)
            for key, title, groups, labels, rows in self.tables
        )

    def __str__(self) -> str:
        return self.markdown()


class _one_torch_thread:
    """A context in which torch (when imported) runs on one thread, restored after: batched
    inference of small networks is several times faster so than on threads that contend with
    the Rust pool stepping the batch."""

    def __enter__(self) -> None:
        self._torch = sys.modules.get("torch")
        if self._torch is not None:
            self._threads = self._torch.get_num_threads()
            self._torch.set_num_threads(1)

    def __exit__(self, *exc: object) -> None:
        if self._torch is not None:
            self._torch.set_num_threads(self._threads)


def _policy_label(spec: Any) -> str:
    if isinstance(spec, (str, Path)):
        return str(spec)
    return str(getattr(spec, "__name__", None) or type(spec).__name__)


def compare(
    policy: Any,
    suite: str | Path | dict = "public",
    reference: str = "tsmc",
    *,
    label: str | None = None,
    others: Sequence[Any] = (),
    floor: bool = True,
    episodes: int | None = None,
    preset: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    num_envs: int = 256,
) -> Comparison:
    """Scores ``policy`` on ``suite`` paired against ``reference`` in one call: the bench's
    paired table (success with its Wilson interval, IQM, mean and p95 of ``rms_after_onset``,
    the paired difference to the reference with its interval, P(better), the verdict and the
    paired excess over the oracle floor), per shift severity, or on the ``faults`` suite per
    fault kind, faulty surface and delay.

    ``policy`` and each of ``others`` is anything `hsv_env.entries.resolve` takes: a
    callable ``obs -> action`` (with an optional ``reset()``; ``stateless = True`` to be called
    on the whole batch), an entry name (``"tsmc_smdo"``), ``"module:callable"``, a training run
    directory, a model ``.zip`` or a packaged policy name. ``reference`` is an entry name (TSMC
    by default). ``floor``: list the oracle from its results file when that file holds these
    episodes (``python -m hsv_env.oracle``; never flown here: it is slow), with each entry's
    excess over it. ``episodes``: at most this many episodes per group (severity or fault
    kind). ``preset``: the sliding-mode gains (default: the suite's conditions). Inference in
    torch runs on one thread meanwhile (the bench's setting; restored after).

    >>> from hsv_env import evaluation as ev
    >>> def damp(obs):  # a rate-damping law: deflection against the rate error
    ...     return -2.0 * obs[..., 9:12] * [1.0, -1.0, 1.0]
    >>> cmp = ev.compare(damp, "public", episodes=2)  # doctest: +SKIP
    >>> print(cmp)  # doctest: +SKIP
    """
    s = load_suite(suite)
    if episodes is not None:
        if episodes < 1:
            raise InvalidInputError(f"episodes: must be >= 1, got {episodes}")
        s = select(s, per_severity=episodes)
    if reference not in entries.NAMES:
        raise InvalidInputError(
            f"reference: {reference!r} is not one of {', '.join(entries.NAMES)}"
        )
    conditions = s.get("conditions", "realistic")
    preset = preset or ("ideal" if conditions == "ideal" else "realistic")
    specs = [(label or _policy_label(policy), policy)]
    specs += [(_policy_label(o), o) for o in others]
    names = [n for n, _ in specs]
    if reference in names or len(set(names)) != len(names):
        raise InvalidInputError(
            f"label: the entries' names must differ from each other and from the reference "
            f"{reference!r}, got {', '.join(names)} (give label=...)"
        )
    built = {n: entries.resolve(p, preset) for n, p in specs}
    built[reference] = entries.make(reference, preset)
    results: dict[str, list[EpisodeResult]] = {}
    with _one_torch_thread():
        for n, p in built.items():
            results[n] = run_suite(p, s, env_kwargs=env_kwargs, num_envs=num_envs)
    floor_name = None
    if floor and not env_kwargs:
        shipped = orr.load(s)
        if shipped is not None:
            floor_name = entries.ORACLE
            results[floor_name] = shipped
    by = "fault" if s.get("group_key") == "fault" else "severity"
    tables = paired_groups(results, reference, floor_name, by)
    for t in tables:
        for r in t[4]:
            r["label"] = entries.LABELS.get(r["entry"], r["entry"])
    return Comparison(str(s.get("name", suite)), reference, floor_name, tables, results)


#: The public names: this module's, and the runners' and metrics' of `hsv_env.rollout`.
__all__ = [
    "ANGLE_ERROR_WEIGHTS",
    "ATTITUDE_ENV_ID",
    "ATTITUDE_METRICS",
    "ATTITUDE_SUMMARY_COLUMNS",
    "Comparison",
    "DT",
    "EpisodeResult",
    "FAULT_DELAYS",
    "FAULT_FIELDS",
    "METRICS",
    "PAIRED_GROUPINGS",
    "STRUCTURAL_KEYS",
    "SUMMARY_COLUMNS",
    "TERMINATION_REASONS",
    "TRACKING_COLUMNS",
    "TrimHold",
    "UNSEEN_SEED_BASE",
    "attitude_episode_metrics",
    "check_suite",
    "compare",
    "cpu_model",
    "distribution_env_kwargs",
    "draw_suite",
    "episode_metrics",
    "episode_steps",
    "evaluate_policies",
    "evaluation_env_kwargs",
    "fault_fields",
    "is_attitude",
    "load_suite",
    "paired_groups",
    "pooled_markdown",
    "pooled_rows",
    "run_batched",
    "run_episode",
    "run_suite",
    "select",
    "summarize",
    "to_markdown",
    "tracking_rows",
    "write_tracking_csv",
]
