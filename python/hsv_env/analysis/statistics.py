"""Suite statistics of docs/benchmark.md §4, over ``scipy.stats.bootstrap``.

Per group of episodes (a severity, usually) and per metric:

- ``mean``, ``iqm`` (interquartile mean: the mean of the middle 50 %, ``scipy.stats.trim_mean``
  with 25 % cut at each end, as rliable's ``aggregate_iqm``) and ``p95`` (95th percentile,
  linear interpolation, ``numpy.percentile``);
- a 95 % percentile-bootstrap confidence interval of the mean and of the IQM
  (``mean_ci = (low, high)``, ``iqm_ci``).

For a learned controller trained with several seeds, the scores form a matrix runs × episodes.
Its intervals come from one resampling scheme, [`runs_episodes_ci`][hsv_env.analysis.statistics.runs_episodes_ci], used for the unpaired
statistics ([`describe`][hsv_env.analysis.statistics.describe], [`group_table`][hsv_env.analysis.statistics.group_table]) and the paired ones ([`paired_difference`][hsv_env.analysis.statistics.paired_difference],
[`probability_of_improvement`][hsv_env.analysis.statistics.probability_of_improvement]) alike: the **episodes are resampled with replacement, the same
resampled episodes for every run, and every run is kept** (``scipy.stats.bootstrap`` with one
sample per run and ``paired=True``); the statistic is taken over the whole resampled matrix. The
episode is the sampling unit of a suite (it is a draw from the scenario distribution, and its
difficulty is what spreads the scores), so it is what is resampled; every run flies the same
episodes, so the runs' scores of one episode are resampled together — resampling each run's
episodes on its own would treat R correlated copies of an episode as R independent episodes and
shrink the interval by up to √R. The runs are kept, not resampled: with the 3–5 seeds of a
training budget a resample of runs has only a handful of distinct values. This is Agarwal et
al.'s stratified bootstrap (NeurIPS 2021, rliable's ``StratifiedBootstrap``) with the roles set
for this benchmark: their tasks are fixed and their runs are the sample; here the episodes are
the sample, and the runs a fixed stratum present in every resample. With one run it is the
ordinary bootstrap over episodes, exactly ([`bootstrap_ci`][hsv_env.analysis.statistics.bootstrap_ci]). (rliable itself is not
imported: its ``arch`` dependency fails to import with current pandas.)

Every interval is seeded (``numpy.random.default_rng(seed)``, PCG64), so a table is reproducible.
NaN values (a metric undefined for an episode) are left out of that metric's statistics. Fewer
than two values give a NaN interval.

"A beats B" means that their intervals separate ([`separated`][hsv_env.analysis.statistics.separated]); otherwise it is a tie.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, TypedDict

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
N_RESAMPLES = 2000
SEED = 0


def iqm(x: Any, axis: int | None = None) -> Any:
    """Interquartile mean: the mean of the values between the 25th and 75th percentiles."""
    return stats.trim_mean(np.asarray(x, dtype=np.float64), 0.25, axis=axis)


def p95(x: Any, axis: int | None = None) -> Any:
    """95th percentile (linear interpolation)."""
    return np.percentile(np.asarray(x, dtype=np.float64), 95, axis=axis)


_POINT: dict[str, Callable[..., Any]] = {
    "mean": lambda x, axis=None: np.mean(x, axis=axis),
    "iqm": iqm,
    "p95": p95,
}


def _statistic(name: str) -> Callable[..., Any]:
    try:
        return _POINT[name]
    except KeyError:
        raise ValueError(f"statistic: must be one of {sorted(_POINT)}, got {name!r}") from None


def _clean(values: Iterable[float]) -> np.ndarray:
    v = np.asarray(list(values) if not isinstance(values, np.ndarray) else values, dtype=np.float64)
    if v.ndim != 1:
        raise ValueError(f"values: must be one-dimensional, got shape {v.shape}")
    return v[~np.isnan(v)]


class _BootstrapSettings(TypedDict):
    """The keywords every interval of this module takes."""

    confidence: float
    n_resamples: int
    seed: int


def _percentile_bootstrap(
    samples: tuple[np.ndarray, ...],
    stat: Callable[..., Any],
    confidence: float,
    n_resamples: int,
    seed: int,
) -> tuple[float, float]:
    """Percentile-bootstrap interval of ``stat`` over ``samples`` (one 1-D sample, or the rows of a
    runs × episodes matrix, resampled with the same episode indices): NaN with fewer than two
    episodes, the value itself when every entry is equal (every resample gives it)."""
    first = samples[0]
    if len(first) < 2:
        return (float("nan"), float("nan"))
    if all(np.all(x == first[0]) for x in samples):
        return (float(first[0]), float(first[0]))
    res = stats.bootstrap(
        samples, stat, n_resamples=n_resamples, confidence_level=confidence,
        paired=len(samples) > 1, method="percentile", vectorized=True,
        random_state=np.random.default_rng(seed),
    )  # fmt: skip
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def bootstrap_ci(
    values: Iterable[float],
    statistic: str = "mean",
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
) -> tuple[float, float]:
    """Percentile-bootstrap interval of ``statistic`` ("mean" or "iqm") of a 1-D sample."""
    f = _statistic(statistic)
    return _percentile_bootstrap(
        (_clean(values),), lambda x, axis: f(x, axis=axis), confidence, n_resamples, seed
    )


def runs_episodes_ci(
    scores: Any,
    statistic: str = "mean",
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
) -> tuple[float, float]:
    """Percentile-bootstrap interval of ``statistic`` ("mean" or "iqm") of a runs × episodes matrix
    (or of a 1-D sample: one run), pooled over the whole matrix: episodes resampled with
    replacement, the same ones in every run, every run kept (module doc). An episode with a NaN in
    any run is left out. One run: [`bootstrap_ci`][hsv_env.analysis.statistics.bootstrap_ci]."""
    s = _runs_matrix(scores, "scores")
    s = s[:, ~np.isnan(s).any(axis=0)]
    if s.shape[0] == 1:
        return bootstrap_ci(s[0], statistic, confidence, n_resamples, seed)
    f = _statistic(statistic)

    def stat(*rows: np.ndarray, axis: int = -1) -> np.ndarray:
        # every row has shape (..., episodes), resampled with the same indices: pool them
        m = np.stack([np.moveaxis(r, axis, -1) for r in rows], axis=-2)
        return f(m.reshape(*m.shape[:-2], -1), axis=-1)

    return _percentile_bootstrap(tuple(s), stat, confidence, n_resamples, seed)


def stratified_ci(
    scores: Any,
    statistic: str = "mean",
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
) -> tuple[float, float]:
    """The interval of a runs × episodes matrix: [`runs_episodes_ci`][hsv_env.analysis.statistics.runs_episodes_ci] (the one scheme)."""
    return runs_episodes_ci(scores, statistic, confidence, n_resamples, seed)


def describe(
    values: Any,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
) -> dict[str, Any]:
    """n, mean, IQM, p95 and the intervals of the mean and IQM of one metric.

    ``values`` is a 1-D sample (one run), or a runs × episodes matrix (intervals of
    [`runs_episodes_ci`][hsv_env.analysis.statistics.runs_episodes_ci]; an episode with a NaN in any run is left out).
    """
    a = np.asarray(values, dtype=np.float64)
    if a.ndim == 2 and a.shape[0] > 1:
        a = a[:, ~np.isnan(a).any(axis=0)]
        flat = a.reshape(-1)
        mean_ci = runs_episodes_ci(a, "mean", confidence, n_resamples, seed)
        iqm_ci = runs_episodes_ci(a, "iqm", confidence, n_resamples, seed)
    else:
        flat = _clean(a.reshape(-1))
        mean_ci = bootstrap_ci(flat, "mean", confidence, n_resamples, seed)
        iqm_ci = bootstrap_ci(flat, "iqm", confidence, n_resamples, seed)
    if len(flat) == 0:
        nan = float("nan")
        return {
            "n": 0,
            "mean": nan,
            "iqm": nan,
            "p95": nan,
            "mean_ci": (nan, nan),
            "iqm_ci": (nan, nan),
        }
    return {
        "n": int(flat.size),
        "mean": float(np.mean(flat)),
        "iqm": float(iqm(flat)),
        "p95": float(p95(flat)),
        "mean_ci": mean_ci,
        "iqm_ci": iqm_ci,
    }


def separated(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether two intervals do not overlap."""
    return bool(a[1] < b[0] or b[1] < a[0])


def _get(r: Any, key: str) -> Any:
    return r[key] if isinstance(r, Mapping) else getattr(r, key)


def group_table(
    results: Sequence[Any],
    metrics: Sequence[str],
    groups: Sequence[str],
    controller: str = "policy",
    group_key: str = "severity",
    run_key: str = "run",
    id_key: str = "id",
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
) -> list[dict[str, Any]]:
    """One flat row per group: success rate and, per metric, ``<m>_mean``, ``<m>_mean_ci_low``,
    ``<m>_mean_ci_high``, ``<m>_iqm``, ``<m>_iqm_ci_low``, ``<m>_iqm_ci_high``, ``<m>_p95``.

    ``results`` are episode results (mappings or objects) with ``group_key``, ``success``,
    ``metrics`` (a mapping) and, for several runs of a learned controller, ``run_key`` (results
    without it count as one run) and ``id_key``. With several runs, every run must have flown
    the same episodes; the intervals are then [`runs_episodes_ci`][hsv_env.analysis.statistics.runs_episodes_ci]'s over runs × episodes.
    """
    rows: list[dict[str, Any]] = []
    for g in groups:
        rs = [r for r in results if _get(r, group_key) == g]
        if not rs:
            continue
        runs = sorted({(_get(r, run_key) if _has(r, run_key) else 0) for r in rs}, key=str)
        row: dict[str, Any] = {
            "controller": controller,
            group_key: g,
            "episodes": len(rs),
            "runs": len(runs),
            "success_rate": float(np.mean([bool(_get(r, "success")) for r in rs])),
        }
        for m in metrics:
            if len(runs) > 1:
                ids = sorted({_get(r, id_key) for r in rs})
                table = {(_get(r, run_key), _get(r, id_key)): _get(r, "metrics")[m] for r in rs}
                missing = [(u, i) for u in runs for i in ids if (u, i) not in table]
                if missing:
                    raise ValueError(
                        f"results: run {missing[0][0]!r} lacks episode {missing[0][1]!r}"
                    )
                data = np.array([[table[(u, i)] for i in ids] for u in runs], dtype=np.float64)
                # an episode where the metric is undefined is left out for every run
                data = data[:, ~np.isnan(data).any(axis=0)]
            else:
                data = np.array([_get(r, "metrics")[m] for r in rs], dtype=np.float64)
            d = describe(data, confidence, n_resamples, seed)
            row[f"{m}_mean"] = d["mean"]
            row[f"{m}_mean_ci_low"], row[f"{m}_mean_ci_high"] = d["mean_ci"]
            row[f"{m}_iqm"] = d["iqm"]
            row[f"{m}_iqm_ci_low"], row[f"{m}_iqm_ci_high"] = d["iqm_ci"]
            row[f"{m}_p95"] = d["p95"]
        rows.append(row)
    return rows


def _has(r: Any, key: str) -> bool:
    return key in r if isinstance(r, Mapping) else hasattr(r, key)


# --------------------------------------------------------------------------- success rates
def wilson_ci(successes: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval of a success rate (``scipy.stats.binomtest(...).proportion_ci``,
    ``method="wilson"``); NaN for n = 0."""
    k, n = int(successes), int(n)
    if n < 0 or not 0 <= k <= max(n, 0):
        raise ValueError(f"successes: need 0 <= successes <= n, got {k} of {n}")
    if n == 0:
        return (float("nan"), float("nan"))
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return (float(ci.low), float(ci.high))


# --------------------------------------------------------------------------- paired comparisons
def _runs_matrix(values: Any, name: str) -> np.ndarray:
    """A runs × episodes matrix from a 1-D sample (one run) or a 2-D one."""
    a = np.asarray(values, dtype=np.float64)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] == 0:
        raise ValueError(f"{name}: expected episodes or runs x episodes, got shape {a.shape}")
    return a


def _pairs(x: Any, y: Any) -> tuple[np.ndarray, np.ndarray]:
    """x and y as aligned (pairs × episodes) matrices: every run of x against every run of y on
    the same episodes; episodes where any value is NaN are left out."""
    xm, ym = _runs_matrix(x, "x"), _runs_matrix(y, "y")
    if xm.shape[1] != ym.shape[1]:
        raise ValueError(f"x, y: must cover the same episodes, got {xm.shape[1]} and {ym.shape[1]}")
    xp = np.repeat(xm, ym.shape[0], axis=0)
    yp = np.tile(ym, (xm.shape[0], 1))
    keep = ~(np.isnan(xp).any(axis=0) | np.isnan(yp).any(axis=0))
    return xp[:, keep], yp[:, keep]


def stratified_mean_ci(
    scores: Any,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
) -> tuple[float, float]:
    """The interval of the pooled mean of a runs × episodes matrix: [`runs_episodes_ci`][hsv_env.analysis.statistics.runs_episodes_ci]."""
    return runs_episodes_ci(scores, "mean", confidence, n_resamples, seed)


def paired_difference(
    x: Any, y: Any, confidence: float = CONFIDENCE, n_resamples: int = N_RESAMPLES, seed: int = SEED
) -> dict[str, Any]:
    """The paired difference x − y on the same episodes: its mean and 95 % bootstrap interval
    (over episodes, every run kept). ``x``, ``y``: one value per episode, or
    runs × episodes; with several runs of x every run is paired with y on each episode and the
    interval is [`runs_episodes_ci`][hsv_env.analysis.statistics.runs_episodes_ci]'s. Lower is better for an error, so a negative
    difference favours x."""
    xp, yp = _pairs(x, y)
    d = xp - yp
    return {"n": int(d.shape[1]), "mean": float(np.mean(d)) if d.size else float("nan"),
            "ci": runs_episodes_ci(d, "mean", confidence, n_resamples, seed)}  # fmt: skip


def improvement_scores(x: Any, y: Any) -> np.ndarray:
    """Per pair, 1 where x < y, ½ where x = y, 0 where x > y (the Mann–Whitney kernel)."""
    xp, yp = _pairs(x, y)
    return (xp < yp) + 0.5 * (xp == yp)


def probability_of_improvement(
    x: Any, y: Any, confidence: float = CONFIDENCE, n_resamples: int = N_RESAMPLES, seed: int = SEED
) -> dict[str, Any]:
    """P(X < Y) over paired episodes (ties count ½; Agarwal et al., NeurIPS 2021), with its 95 %
    bootstrap interval: the probability that x has the lower error on an episode."""
    s = improvement_scores(x, y)
    return {"n": int(s.shape[1]), "p": float(np.mean(s)) if s.size else float("nan"),
            "ci": runs_episodes_ci(s, "mean", confidence, n_resamples, seed)}  # fmt: skip


def verdict(ci: tuple[float, float]) -> str:
    """For an interval of x − y (an error: lower is better): ``"better"`` when it lies below zero,
    ``"worse"`` above, ``"tie"`` when it contains zero (docs/benchmark.md §4: "A beats B")."""
    lo, hi = ci
    if np.isnan(lo) or np.isnan(hi):
        return "tie"
    return "better" if hi < 0 else "worse" if lo > 0 else "tie"


# --------------------------------------------------------------------------- paired suite table
def _flown(mat: np.ndarray, success: np.ndarray, only_flown: bool) -> np.ndarray:
    """``mat`` with NaN where the episode failed (``only_flown``), else ``mat`` itself."""
    return np.where(success > 0.5, mat, np.nan) if only_flown else mat


def _paired_or_nan(x: np.ndarray, y: np.ndarray, kw: _BootstrapSettings) -> dict[str, Any]:
    """[`paired_difference`][hsv_env.analysis.statistics.paired_difference], or NaN with ``n`` = 0 when no episode pairs (none both fly)."""
    xp, _ = _pairs(x, y)
    if xp.shape[1] == 0:
        return {"n": 0, "mean": float("nan"), "ci": (float("nan"), float("nan"))}
    return paired_difference(x, y, **kw)


def _improvement_or_nan(x: np.ndarray, y: np.ndarray, kw: _BootstrapSettings) -> dict[str, Any]:
    """[`probability_of_improvement`][hsv_env.analysis.statistics.probability_of_improvement], or NaN with ``n`` = 0 when no episode pairs."""
    xp, _ = _pairs(x, y)
    if xp.shape[1] == 0:
        return {"n": 0, "p": float("nan"), "ci": (float("nan"), float("nan"))}
    return probability_of_improvement(x, y, **kw)


def _records_by_id(
    rs: Sequence[Any], run_key: str, id_key: str
) -> tuple[list[Any], dict[Any, dict[Any, Any]]]:
    runs = sorted({(_get(r, run_key) if _has(r, run_key) else 0) for r in rs}, key=str)
    table: dict[Any, dict[Any, Any]] = {u: {} for u in runs}
    for r in rs:
        table[_get(r, run_key) if _has(r, run_key) else 0][_get(r, id_key)] = r
    return runs, table


def _matrix(
    rs: Sequence[Any], ids: Sequence[Any], metric: str, run_key: str, id_key: str
) -> np.ndarray:
    runs, table = _records_by_id(rs, run_key, id_key)
    for u in runs:
        missing = [i for i in ids if i not in table[u]]
        if missing:
            raise ValueError(f"results: run {u!r} lacks episode {missing[0]!r}")
    if metric == "success":
        return np.array([[float(bool(_get(table[u][i], "success"))) for i in ids] for u in runs])
    return np.array(
        [[_get(table[u][i], "metrics")[metric] for i in ids] for u in runs], dtype=np.float64
    )


def _against_reference(row: dict[str, Any], name: str, reference: str, floor: str | None,
                       pm: Mapping[str, np.ndarray], axis_pm: Mapping[str, Mapping[str, np.ndarray]],
                       axes: Sequence[str], flown_pairs: bool, kw: _BootstrapSettings) -> None:  # fmt: skip
    """A paired-table row's figures against the reference: the paired difference (per axis too),
    P(better), the verdict and, with ``flown_pairs``, the pairs and their means."""
    if name == reference:
        row.update(
            diff=0.0,
            diff_ci=(0.0, 0.0),
            p_better=0.5,
            p_better_ci=(0.5, 0.5),
            verdict="reference",
        )
        for a in axes:
            row.update({f"diff_{a}": 0.0, f"diff_{a}_ci": (0.0, 0.0)})
        if flown_pairs:
            own = pm[name][:, ~np.isnan(pm[name]).any(axis=0)]
            mean = float(np.mean(own)) if own.size else float("nan")
            row.update(pairs=int(own.shape[1]), pair_mean=mean, pair_ref_mean=mean)
    else:
        pd = _paired_or_nan(pm[name], pm[reference], kw)
        pi = _improvement_or_nan(pm[name], pm[reference], kw)
        row.update(diff=pd["mean"], diff_ci=pd["ci"], p_better=pi["p"], p_better_ci=pi["ci"],
                   verdict="floor" if name == floor else verdict(pd["ci"]))  # fmt: skip
        for a in axes:
            da = _paired_or_nan(axis_pm[a][name], axis_pm[a][reference], kw)
            row.update({f"diff_{a}": da["mean"], f"diff_{a}_ci": da["ci"]})
        if flown_pairs:
            xp, yp = _pairs(pm[name], pm[reference])
            row.update(pairs=pd["n"],
                       pair_mean=float(np.mean(xp)) if xp.size else float("nan"),
                       pair_ref_mean=float(np.mean(yp)) if yp.size else float("nan"))  # fmt: skip


def _against_floor(row: dict[str, Any], name: str, floor: str | None,
                   pm: Mapping[str, np.ndarray], flown_pairs: bool, kw: _BootstrapSettings) -> None:  # fmt: skip
    """A paired-table row's excess over the floor (NaN without one, zero for the floor's own)."""
    nan2 = (float("nan"), float("nan"))
    if floor is None or name == floor:
        row.update(
            excess=float("nan") if floor is None else 0.0,
            excess_ci=nan2 if floor is None else (0.0, 0.0),
        )
        if flown_pairs:
            row["excess_pairs"] = 0 if floor is None else row.get("pairs", 0)
    else:
        ex = _paired_or_nan(pm[name], pm[floor], kw)
        row.update(excess=ex["mean"], excess_ci=ex["ci"])
        if flown_pairs:
            row["excess_pairs"] = ex["n"]


def paired_table(
    results: Mapping[str, Sequence[Any]],
    reference: str,
    floor: str | None = None,
    metric: str = "rms_after_onset",
    groups: Sequence[Any] = (),
    group_key: str = "severity",
    run_key: str = "run",
    id_key: str = "id",
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
    flown_pairs: bool = False,
    axes: Sequence[str] = (),
) -> list[dict[str, Any]]:
    """The paired suite table of docs/benchmark.md §4: one row per group and entry.

    ``results`` maps an entry's name to its episode results (mappings or objects with
    ``group_key``, ``id_key``, ``success``, ``metrics`` and, for several training seeds,
    ``run_key``). Every entry must have flown the same episodes of a group. Per row: the
    success count and rate with its Wilson interval; the mean, IQM and p95 of ``metric`` with
    bootstrap intervals of the mean and IQM; against ``reference`` the paired difference
    (``diff``, ``diff_ci``), P(X < reference) (``p_better``, ``p_better_ci``) and the verdict
    (``better`` / ``worse`` / ``tie`` / ``reference``); against ``floor`` (the oracle, listed but
    never ranked) the paired excess (``excess``, ``excess_ci``). Pooled over runs when an entry
    has several (intervals of [`runs_episodes_ci`][hsv_env.analysis.statistics.runs_episodes_ci]).

    ``flown_pairs`` (the faults tables, docs/benchmark.md §3.2): the paired difference, P(better),
    the verdict and the excess are taken over the episodes **both** entries fly (every run of
    each), and the row also gives their number (``pairs``; ``excess_pairs`` against the floor)
    and the two means over them (``pair_mean``, ``pair_ref_mean``); the reference's own row
    counts the episodes it flies. ``axes``: further metrics (``rms_after_onset_p``, …) whose
    paired difference to the reference is given on the same pairs, ``diff_<axis>`` and
    ``diff_<axis>_ci``. The success figures and the unpaired mean, IQM and p95 cover every
    episode either way."""
    if reference not in results:
        raise ValueError(
            f"reference: {reference!r} is not an entry (entries: {', '.join(results)})"
        )
    if floor is not None and floor not in results:
        raise ValueError(f"floor: {floor!r} is not an entry (entries: {', '.join(results)})")
    kw: _BootstrapSettings = {"confidence": confidence, "n_resamples": n_resamples, "seed": seed}
    rows: list[dict[str, Any]] = []
    for g in groups:
        by_entry = {n: [r for r in rs if _get(r, group_key) == g] for n, rs in results.items()}
        ref = by_entry[reference]
        if not ref:
            continue
        ids = sorted({_get(r, id_key) for r in ref}, key=str)
        mats = {n: _matrix(rs, ids, metric, run_key, id_key) for n, rs in by_entry.items() if rs}
        succ = {n: _matrix(rs, ids, "success", run_key, id_key) for n, rs in by_entry.items() if rs}
        # the matrices the pairs are taken on: with flown_pairs, NaN where an episode failed
        # (_pairs leaves out every episode with a NaN in a run of either entry)
        pm = {n: _flown(m, succ[n], flown_pairs) for n, m in mats.items()}
        axis_pm = {
            a: {n: _flown(_matrix(rs, ids, a, run_key, id_key), succ[n], flown_pairs)
                for n, rs in by_entry.items() if rs}
            for a in axes
        }  # fmt: skip
        for name, m in mats.items():
            s = succ[name]
            k, n = int(s.sum()), int(s.size)
            d = describe(m if m.shape[0] > 1 else m[0], **kw)
            row: dict[str, Any] = {
                "entry": name, group_key: g, "episodes": len(ids), "runs": int(m.shape[0]),
                "successes": k, "trials": n, "success_rate": k / n, "success_ci": wilson_ci(k, n, confidence),
                "metric": metric, "mean": d["mean"], "mean_ci": d["mean_ci"], "iqm": d["iqm"],
                "iqm_ci": d["iqm_ci"], "p95": d["p95"], "floor": name == floor, "reference": name == reference,
            }  # fmt: skip
            _against_reference(row, name, reference, floor, pm, axis_pm, axes, flown_pairs, kw)
            _against_floor(row, name, floor, pm, flown_pairs, kw)
            rows.append(row)
    return rows


# --------------------------------------------------------------------------- the one table formatter
def fmt_ci(value: float, ci: tuple[float, float] | Sequence[float] | None = None, digits: int = 3,
           signed: bool = False, scale: float = 1.0) -> str:  # fmt: skip
    """``0.042 [0.040, 0.044]`` (``signed``: ``+0.004 [+0.001, +0.007]``); ``–`` for a missing value."""
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "–"
    f = f"{{:{'+' if signed else ''}.{digits}f}}"
    out = f.format(value * scale)
    if ci is not None and not any(v is None or np.isnan(v) for v in ci):
        out += f" [{f.format(ci[0] * scale)}, {f.format(ci[1] * scale)}]"
    return out


#: A column of a table: its header and how a row gives its cell.
Column = tuple[str, Callable[[Mapping[str, Any]], str]]


def _summary_ci(r: dict[str, Any], m: str, stat: str) -> str:
    return fmt_ci(r[f"{m}_{stat}"], (r[f"{m}_{stat}_ci_low"], r[f"{m}_{stat}_ci_high"]), 3)


#: Columns of the per-entry suite table of [`summarize`][hsv_env.evaluation.summarize] rows (rates °/s, variation °/step).
SUMMARY_COLUMNS = (
    ("controller", lambda r: str(r["controller"])),
    ("success %", lambda r: f"{100 * r['success_rate']:.0f}"),
    ("RMS after onset: mean [95 % CI]", lambda r: _summary_ci(r, "rms_after_onset", "mean")),
    ("IQM [95 % CI]", lambda r: _summary_ci(r, "rms_after_onset", "iqm")),
    ("p95", lambda r: f"{r['rms_after_onset_p95']:.3f}"),
    ("RMS mean (p / q / r)", lambda r: f"{r['rms_mean']:.3f} ({r['rms_p_mean']:.3f} / {r['rms_q_mean']:.3f} / "
                                       f"{r['rms_r_mean']:.3f})"),
    ("peak q after onset mean / p95",
     lambda r: f"{r['peak_error_after_onset_q_mean']:.3f} / {r['peak_error_after_onset_q_p95']:.3f}"),
    ("control variation [°/step]", lambda r: f"{r['control_variation_mean']:.3f}"),
    ("saturation", lambda r: f"{r['saturation_mean']:.3f}"),
)  # fmt: skip


#: Columns of the attitude task's per-entry table (angles in degrees, docs/attitude.md).
ATTITUDE_SUMMARY_COLUMNS = (
    ("controller", lambda r: str(r["controller"])),
    ("success %", lambda r: f"{100 * r['success_rate']:.0f}"),
    ("angle RMS after onset [°]: mean [95 % CI]", lambda r: _summary_ci(r, "angle_rms_after_onset", "mean")),
    ("IQM [95 % CI]", lambda r: _summary_ci(r, "angle_rms_after_onset", "iqm")),
    ("p95", lambda r: f"{r['angle_rms_after_onset_p95']:.3f}"),
    ("α / β / μ RMS after onset [°]",
     lambda r: f"{r['angle_rms_after_onset_alpha_mean']:.3f} / {r['angle_rms_after_onset_beta_mean']:.3f} / "
               f"{r['angle_rms_after_onset_mu_mean']:.3f}"),
    ("effort", lambda r: f"{r['effort_mean']:.4f}"),
    ("control variation [°/step]", lambda r: f"{r['control_variation_mean']:.3f}"),
    ("saturation", lambda r: f"{r['saturation_mean']:.3f}"),
)  # fmt: skip


def default_columns(rows: Sequence[Mapping[str, Any]]) -> Sequence[Column]:
    """The columns [`markdown`][hsv_env.analysis.statistics.markdown] uses when it is given none: `PAIRED_COLUMNS` for
    [`paired_table`][hsv_env.analysis.statistics.paired_table] rows (`FLOWN_PAIRED_COLUMNS` for those made with
    ``flown_pairs=True`` and the per-axis differences), the suite table of
    `SUMMARY_COLUMNS` for [`hsv_env.evaluation.summarize`][hsv_env.evaluation.summarize] rows,
    else one column per key of the first row."""
    if not rows:
        raise ValueError("markdown: no rows (and so no columns to infer)")
    first = rows[0]
    if not isinstance(first, Mapping):
        raise ValueError(f"markdown: rows must be mappings, got {type(first).__name__}")
    if {"diff", "diff_ci", "verdict", "excess"} <= set(first):
        if "pairs" in first and all(f"diff_{a}" in first for a in AFTER_ONSET_AXES):
            return FLOWN_PAIRED_COLUMNS
        return PAIRED_COLUMNS
    if {"controller", "success_rate", "rms_after_onset_mean_ci_low"} <= set(first):
        return SUMMARY_COLUMNS
    return [(str(k), (lambda r, k=k: str(r.get(k, "")))) for k in first]


def markdown(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[Column] | None = None,
    group_key: str | None = "severity",
    groups: Sequence[Any] | None = None,
    heading: Callable[[Any, Sequence[Mapping[str, Any]]], str] | None = None,
) -> str:
    """Every table of the package: a markdown table of ``rows`` with ``columns`` (default: those
    of [`default_columns`][hsv_env.analysis.statistics.default_columns], which knows the paired and the suite rows), one table per value
    of ``group_key`` (in the order of ``groups``, or of first appearance) under a bold heading
    (``heading(group, rows)``, default ``**group** (n episodes)``), or a single table with
    ``group_key=None`` or when the rows have no ``group_key``."""
    cols: Sequence[Column] = default_columns(rows) if columns is None else columns
    if group_key is not None and rows and group_key not in rows[0]:
        # rows of hsv_env.evaluation.compare name their grouping; others make one table
        group_key = str(rows[0]["by"]) if "by" in rows[0] else None

    def table(rs: Sequence[Mapping[str, Any]]) -> list[str]:
        lines = ["| " + " | ".join(h for h, _ in cols) + " |", "|" + "---|" * len(cols)]
        lines += ["| " + " | ".join(f(r) for _, f in cols) + " |" for r in rs]
        return lines

    if group_key is None:
        return "\n".join(table(rows)) + "\n"
    order = list(groups) if groups is not None else list(dict.fromkeys(r[group_key] for r in rows))
    out: list[str] = []
    for g in order:
        rs = [r for r in rows if r[group_key] == g]
        if not rs:
            continue
        head = heading(g, rs) if heading else f"**{g}** ({rs[0].get('episodes', len(rs))} episodes)"
        out += ["", head, "", *table(rs)]
    return "\n".join(out).lstrip("\n") + "\n"


def _entry_cell(r: Mapping[str, Any]) -> str:
    name = str(r["label"] if "label" in r else r["entry"])
    if r.get("floor"):
        return f"{name} (floor, not ranked)"
    if r.get("reference"):
        return f"{name} (reference)"
    return name


#: The paired headline table (docs/benchmark.md §4) of [`paired_table`][hsv_env.analysis.statistics.paired_table] rows; errors in °/s.
PAIRED_COLUMNS: tuple[Column, ...] = (
    ("entry", _entry_cell),
    ("success % [95 % Wilson]", lambda r: fmt_ci(r["success_rate"], r["success_ci"], 1, scale=100.0)),
    ("IQM [95 % CI]", lambda r: fmt_ci(r["iqm"], r["iqm_ci"], 4)),
    ("mean [95 % CI]", lambda r: fmt_ci(r["mean"], r["mean_ci"], 4)),
    ("p95", lambda r: fmt_ci(r["p95"], None, 4)),
    ("paired Δ vs reference [95 % CI]",
     lambda r: "–" if r.get("reference") else fmt_ci(r["diff"], r["diff_ci"], 4, signed=True)),
    ("P(better than reference) [95 % CI]",
     lambda r: "–" if r.get("reference") else fmt_ci(r["p_better"], r["p_better_ci"], 2)),
    ("verdict", lambda r: "–" if r.get("reference") or r.get("floor") else str(r["verdict"])),
    ("excess over oracle [95 % CI]",
     lambda r: "–" if r.get("floor") else fmt_ci(r["excess"], r["excess_ci"], 4, signed=True)),
)  # fmt: skip


def paired_markdown(rows: Sequence[Mapping[str, Any]], groups: Sequence[str] | None = None,
                    group_key: str = "severity") -> str:  # fmt: skip
    """[`markdown`][hsv_env.analysis.statistics.markdown] of [`paired_table`][hsv_env.analysis.statistics.paired_table] rows with `PAIRED_COLUMNS`."""

    def heading(g: str, rs: Sequence[Mapping[str, Any]]) -> str:
        ref = next((r for r in rs if r.get("reference")), rs[0])
        return (f"**{g}** ({ref['episodes']} paired episodes; {ref['metric']} in °/s; reference "
                f"{ref.get('label', ref['entry'])})")  # fmt: skip

    return markdown(rows, PAIRED_COLUMNS, group_key, groups, heading)


def _pairs_cell(r: Mapping[str, Any]) -> str:
    if r.get("reference"):
        return f"{r['pairs']} flown"
    return str(r["pairs"])


def _axis_column(axis: str) -> Column:
    return (f"Δ {axis[-1]} [95 % CI]",
            lambda r: "–" if r.get("reference") else fmt_ci(r[f"diff_{axis}"], r[f"diff_{axis}_ci"], 4,
                                                              signed=True))  # fmt: skip


#: The per-axis metrics of the faults tables (docs/benchmark.md §3.2), beside ``rms_after_onset``.
AFTER_ONSET_AXES: tuple[str, ...] = ("rms_after_onset_p", "rms_after_onset_q", "rms_after_onset_r")

#: The faults headline (docs/benchmark.md §3.2) of [`paired_table`][hsv_env.analysis.statistics.paired_table] rows made with
#: ``flown_pairs=True`` and ``axes=AFTER_ONSET_AXES``: success first, then the paired
#: ``rms_after_onset`` (combined and per axis) over the episodes both the entry and the
#: reference fly, with their number; errors in °/s.
FLOWN_PAIRED_COLUMNS: tuple[Column, ...] = (
    ("entry", _entry_cell),
    ("success % [95 % Wilson]", lambda r: fmt_ci(r["success_rate"], r["success_ci"], 1, scale=100.0)),
    ("pairs", _pairs_cell),
    ("mean on pairs: entry / reference",
     lambda r: f"{fmt_ci(r['pair_mean'], None, 4)} / {fmt_ci(r['pair_ref_mean'], None, 4)}"),
    ("paired Δ vs reference [95 % CI]",
     lambda r: "–" if r.get("reference") else fmt_ci(r["diff"], r["diff_ci"], 4, signed=True)),
    *(_axis_column(a) for a in AFTER_ONSET_AXES),
    ("P(better than reference) [95 % CI]",
     lambda r: "–" if r.get("reference") else fmt_ci(r["p_better"], r["p_better_ci"], 2)),
    ("verdict", lambda r: "–" if r.get("reference") or r.get("floor") or not r["pairs"] else str(r["verdict"])),
    ("excess over oracle [95 % CI] (pairs)",
     lambda r: "–" if r.get("floor") or np.isnan(r["excess"]) else
     f"{fmt_ci(r['excess'], r['excess_ci'], 4, signed=True)} ({r['excess_pairs']})"),
)  # fmt: skip


def flown_paired_markdown(rows: Sequence[Mapping[str, Any]], groups: Sequence[Any] | None = None,
                          group_key: str = "fault",
                          labels: Mapping[Any, str] | None = None) -> str:  # fmt: skip
    """[`markdown`][hsv_env.analysis.statistics.markdown] of [`paired_table`][hsv_env.analysis.statistics.paired_table] rows made with ``flown_pairs=True`` and
    ``axes=AFTER_ONSET_AXES``, with `FLOWN_PAIRED_COLUMNS` (the faults headline);
    ``labels`` names the groups in the headings (default: the group itself)."""

    def heading(g: Any, rs: Sequence[Mapping[str, Any]]) -> str:
        ref = next((r for r in rs if r.get("reference")), rs[0])
        name = (labels or {}).get(g, str(g))
        return (f"**{name}** ({ref['episodes']} episodes; {ref['metric']} in °/s on the episodes both "
                f"the entry and the reference {ref.get('label', ref['entry'])} fly)")  # fmt: skip

    return markdown(rows, FLOWN_PAIRED_COLUMNS, group_key, groups, heading)


def _summary_cell(r: Mapping[str, Any]) -> str:
    succ = fmt_ci(r["success_rate"], None, 1, scale=100.0)
    mean = fmt_ci(r["mean"], None, 4)
    if r.get("reference"):
        return f"{succ} · {mean} · reference"
    diff = fmt_ci(r["diff"], None, 4, signed=True)
    return f"{succ} · {mean} · {diff}" + ("" if r.get("floor") else f" ({r['verdict']})")


def summary_markdown(rows: Sequence[Mapping[str, Any]], groups: Sequence[str],
                     group_key: str = "severity") -> str:  # fmt: skip
    """The compact form of [`paired_markdown`][hsv_env.analysis.statistics.paired_markdown]: one row per entry (in the order of ``rows``),
    one cell per group: success %, the mean of the metric and the paired difference to the
    reference with the verdict (``100.0 · 0.0554 · -0.0143 (better)``)."""
    entries = list(dict.fromkeys(str(r["entry"]) for r in rows))
    cell = {(str(r["entry"]), r[group_key]): r for r in rows}
    present = [g for g in groups if any((e, g) in cell for e in entries)]

    def column(g: str) -> Column:
        return (
            str(g),
            lambda e: _summary_cell(cell[(e["entry"], g)]) if (e["entry"], g) in cell else "–",
        )

    first = {str(r["entry"]): r for r in reversed(rows)}
    return markdown([first[e] for e in entries], [("entry", _entry_cell), *map(column, present)],
                    group_key=None)  # fmt: skip
