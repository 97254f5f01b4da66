"""Suite statistics of docs/benchmark.md §4, over ``scipy.stats.bootstrap``.

Per group of episodes (a severity, usually) and per metric:

- ``mean``, ``iqm`` (interquartile mean: the mean of the middle 50 %, ``scipy.stats.trim_mean``
  with 25 % cut at each end, as rliable's ``aggregate_iqm``) and ``p95`` (95th percentile,
  linear interpolation, ``numpy.percentile``);
- a 95 % percentile-bootstrap confidence interval of the mean and of the IQM
  (``mean_ci = (low, high)``, ``iqm_ci``).

For a learned controller trained with several seeds, the scores form a matrix runs × episodes.
The interval is then a *stratified* bootstrap as in Agarwal et al. (NeurIPS 2021, rliable's
``StratifiedBootstrap``): the runs are resampled with replacement independently within each
episode, and the statistic is taken over the whole resampled matrix. It is computed by
``scipy.stats.bootstrap`` with one sample per episode (scipy resamples each sample independently),
so no resampling is written here. (rliable itself is not imported: its ``arch`` dependency fails to
import with current pandas.)

Every interval is seeded (``numpy.random.default_rng(seed)``, PCG64), so a table is reproducible.
NaN values (a metric undefined for an episode) are left out of that metric's statistics. Fewer
than two values give a NaN interval.

"A beats B" means that their intervals separate (:func:`separated`); otherwise it is a tie.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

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


def bootstrap_ci(
    values: Iterable[float],
    statistic: str = "mean",
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
) -> tuple[float, float]:
    """Percentile-bootstrap interval of ``statistic`` ("mean" or "iqm") of a 1-D sample."""
    v = _clean(values)
    f = _statistic(statistic)
    if len(v) < 2:
        return (float("nan"), float("nan"))
    if np.all(v == v[0]):  # a constant sample: every resample gives the same value
        return (float(v[0]), float(v[0]))
    res = stats.bootstrap(
        (v,), lambda x, axis: f(x, axis=axis), n_resamples=n_resamples,
        confidence_level=confidence, method="percentile", vectorized=True,
        random_state=np.random.default_rng(seed),
    )  # fmt: skip
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def stratified_ci(
    scores: Any,
    statistic: str = "mean",
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
) -> tuple[float, float]:
    """Stratified bootstrap interval over a runs × episodes matrix (runs resampled per episode).

    NaN entries are not allowed here (a learned controller's metrics are defined per episode).
    """
    s = np.asarray(scores, dtype=np.float64)
    if s.ndim != 2:
        raise ValueError(f"scores: must be a runs x episodes matrix, got shape {s.shape}")
    if np.isnan(s).any():
        raise ValueError("scores: must not contain NaN")
    f = _statistic(statistic)
    runs, episodes = s.shape
    if runs < 2:
        return bootstrap_ci(s[0], statistic, confidence, n_resamples, seed)
    if np.all(s == s.flat[0]):
        return (float(s.flat[0]), float(s.flat[0]))

    def stat(*columns: np.ndarray, axis: int) -> np.ndarray:
        # each column has shape (..., runs); stack to (..., runs, episodes) and pool them
        m = np.stack(columns, axis=-1)
        return f(m.reshape(*m.shape[:-2], runs * episodes), axis=-1)

    res = stats.bootstrap(
        tuple(s[:, j] for j in range(episodes)), stat, n_resamples=n_resamples,
        confidence_level=confidence, method="percentile", vectorized=True,
        random_state=np.random.default_rng(seed),
    )  # fmt: skip
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def describe(
    values: Any,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
) -> dict[str, Any]:
    """n, mean, IQM, p95 and the intervals of the mean and IQM of one metric.

    ``values`` is a 1-D sample (one run), or a runs × episodes matrix (stratified intervals).
    """
    a = np.asarray(values, dtype=np.float64)
    if a.ndim == 2 and a.shape[0] > 1:
        flat = a.reshape(-1)
        mean_ci = stratified_ci(a, "mean", confidence, n_resamples, seed)
        iqm_ci = stratified_ci(a, "iqm", confidence, n_resamples, seed)
    else:
        flat = _clean(a.reshape(-1))
        mean_ci = bootstrap_ci(flat, "mean", confidence, n_resamples, seed)
        iqm_ci = bootstrap_ci(flat, "iqm", confidence, n_resamples, seed)
    if len(flat) == 0:
        nan = float("nan")
        return {"n": 0, "mean": nan, "iqm": nan, "p95": nan, "mean_ci": (nan, nan), "iqm_ci": (nan, nan)}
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
    the same episodes; the intervals are then stratified over runs × episodes.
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
                    raise ValueError(f"results: run {missing[0][0]!r} lacks episode {missing[0][1]!r}")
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
