"""The bench statistics (docs/benchmark.md §4) on cases with a known answer."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from hsv_env.analysis import statistics as st


def test_point_statistics_known_values() -> None:
    x = np.arange(1.0, 9.0)  # 1..8: the middle 50 % is 3, 4, 5, 6
    assert st.iqm(x) == pytest.approx(4.5)
    assert st.p95(np.arange(0.0, 101.0)) == pytest.approx(95.0)
    d = st.describe(x)
    assert d["n"] == 8 and d["mean"] == pytest.approx(4.5) and d["iqm"] == pytest.approx(4.5)
    # the IQM ignores outliers, the mean does not
    y = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 1000.0])
    assert st.iqm(y) == pytest.approx(4.5)
    assert st.describe(y)["mean"] == pytest.approx(128.5)


def test_mean_interval_matches_the_normal_theory_interval() -> None:
    # for n = 400 draws of N(2, 1) the 95 % interval of the mean is mean ± 1.96 s/√n (≈ ± 0.098)
    rng = np.random.default_rng(7)
    x = rng.normal(2.0, 1.0, 400)
    lo, hi = st.bootstrap_ci(x, "mean", n_resamples=4000)
    half = 1.96 * x.std(ddof=1) / np.sqrt(len(x))
    assert lo == pytest.approx(x.mean() - half, abs=0.015)
    assert hi == pytest.approx(x.mean() + half, abs=0.015)
    ilo, ihi = st.bootstrap_ci(x, "iqm")
    assert ilo < st.iqm(x) < ihi
    # reproducible from the seed
    assert st.bootstrap_ci(x, "mean", n_resamples=4000) == (lo, hi)


def test_degenerate_and_small_samples() -> None:
    assert st.bootstrap_ci([0.3] * 25) == (0.3, 0.3)
    assert all(np.isnan(st.bootstrap_ci([1.0])))
    d = st.describe([np.nan, 2.0, 4.0, np.nan])
    assert d["n"] == 2 and d["mean"] == 3.0
    with pytest.raises(ValueError, match="statistic"):
        st.bootstrap_ci([1.0, 2.0], "median")


def test_runs_episodes_interval_known_variance() -> None:
    # runs x episodes scores b_e + c_re: a spread episode difficulty b_e and a small run-to-run
    # scatter c_re. With the runs kept and the episodes resampled (the same ones in every run),
    # the pooled mean is the mean over E episodes of the per-episode run average m_e, so its
    # standard error is sd(m_e)/sqrt(E).
    rng = np.random.default_rng(11)
    episodes, runs = 400, 3
    b = rng.lognormal(-3.0, 0.8, episodes)
    scores = b + rng.normal(0.0, 0.002, (runs, episodes))
    lo, hi = st.runs_episodes_ci(scores, "mean", n_resamples=4000)
    se = scores.mean(axis=0).std(ddof=1) / np.sqrt(episodes)
    assert lo < scores.mean() < hi
    assert (hi - lo) / 2 == pytest.approx(1.96 * se, rel=0.12)
    # resampling each run's episodes on its own would count the R correlated copies of an
    # episode as R episodes: an interval about sqrt(R) too narrow
    indep = stats.bootstrap(tuple(scores), lambda *r, axis: np.mean(np.stack(r), axis=0).mean(axis=axis),
                            n_resamples=4000, method="percentile", vectorized=True,
                            random_state=np.random.default_rng(0)).confidence_interval  # fmt: skip
    assert (indep.high - indep.low) == pytest.approx((hi - lo) / np.sqrt(runs), rel=0.15)


def test_runs_episodes_interval_reduces_to_the_episode_bootstrap() -> None:
    rng = np.random.default_rng(5)
    x = rng.lognormal(-3.0, 1.0, 300)
    one = st.bootstrap_ci(x, "mean")
    # one run: the ordinary bootstrap over episodes, exactly
    assert st.runs_episodes_ci(x, "mean") == one
    assert st.runs_episodes_ci(x[None, :], "iqm") == st.bootstrap_ci(x, "iqm")
    # R identical runs carry no more information than one: the same interval (up to resampling)
    lo, hi = st.runs_episodes_ci(np.stack([x] * 4), "mean", n_resamples=4000)
    olo, ohi = st.bootstrap_ci(x, "mean", n_resamples=4000)
    assert hi - lo == pytest.approx(ohi - olo, rel=0.08)
    # runs that differ by a constant: every resample keeps every run, so the interval is the
    # one-run interval shifted by the mean offset
    lo2, hi2 = st.runs_episodes_ci(np.stack([x, x + 1.0]), "mean", n_resamples=4000)
    assert (lo2, hi2) == pytest.approx((lo + 0.5, hi + 0.5), abs=0.1 * (hi - lo))
    # constant within each run: no resample moves the pooled mean
    assert st.runs_episodes_ci(
        np.array([[1.0] * 50, [3.0] * 50]), n_resamples=300
    ) == pytest.approx((2.0, 2.0))
    # an episode undefined in any run is left out of every run
    m = np.stack([x, x + 1.0])
    m[1, :10] = np.nan
    assert st.runs_episodes_ci(m) == st.runs_episodes_ci(np.stack([x[10:], x[10:] + 1.0]))


def test_one_scheme_for_unpaired_and_paired_intervals() -> None:
    rng = np.random.default_rng(9)
    y = rng.lognormal(-3.0, 1.0, 120)
    x = np.stack([y * f + rng.normal(0, 0.003, 120) for f in (0.9, 0.95, 1.0)])  # 3 runs
    assert st.describe(x)["mean_ci"] == st.runs_episodes_ci(x, "mean")
    assert st.describe(x)["iqm_ci"] == st.runs_episodes_ci(x, "iqm")
    assert st.stratified_ci(x, "iqm") == st.runs_episodes_ci(x, "iqm")
    assert st.paired_difference(x, y)["ci"] == st.runs_episodes_ci(x - y, "mean")
    s = (x < y) + 0.5 * (x == y)
    assert st.probability_of_improvement(x, y)["ci"] == st.runs_episodes_ci(s, "mean")


def test_group_table_single_and_multi_run() -> None:
    res = [
        {"severity": "mild", "id": f"e{i}", "success": i != 0, "metrics": {"rms": float(i)}}
        for i in range(1, 9)
    ]
    rows = st.group_table(res, ["rms"], ["nominal", "mild"])
    assert len(rows) == 1
    r = rows[0]
    assert r["severity"] == "mild" and r["episodes"] == 8 and r["runs"] == 1
    assert r["success_rate"] == 1.0
    assert r["rms_mean"] == pytest.approx(4.5) and r["rms_iqm"] == pytest.approx(4.5)
    assert r["rms_mean_ci_low"] < 4.5 < r["rms_mean_ci_high"]
    multi = [
        {**e, "run": k, "metrics": {"rms": e["metrics"]["rms"] + k}} for k in range(3) for e in res
    ]
    m = st.group_table(multi, ["rms"], ["mild"])[0]
    assert m["runs"] == 3 and m["episodes"] == 24
    assert m["rms_mean"] == pytest.approx(5.5)
    assert m["rms_mean_ci_low"] < 5.5 < m["rms_mean_ci_high"]
    with pytest.raises(ValueError, match="lacks episode"):
        st.group_table(multi[:-1], ["rms"], ["mild"])


def test_separated() -> None:
    assert st.separated((0.0, 1.0), (1.5, 2.0))
    assert not st.separated((0.0, 1.0), (0.5, 2.0))


def test_cpu_model_is_the_proc_cpuinfo_model_name(monkeypatch, tmp_path):
    """Every figure and timing names its CPU through one helper: ``evaluation.cpu_model``."""
    from pathlib import Path

    from hsv_env import evaluation as ev

    real = Path.read_text
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t: Example CPU 9000 @ 3.00GHz\nflags\t: x\n")

    def fake(self, *args, **kwargs):
        return real(info if str(self) == "/proc/cpuinfo" else self, *args, **kwargs)

    monkeypatch.setattr(Path, "read_text", fake)
    assert ev.cpu_model() == "Example CPU 9000 @ 3.00GHz"
    info.write_text("processor\t: 0\n")
    assert ev.cpu_model()  # the platform's string, never empty
    assert ev.cpu_model() != "Example CPU 9000 @ 3.00GHz"
