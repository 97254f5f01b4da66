"""Known-answer tests of the paired statistics of docs/benchmark.md §4 (hsv_env.analysis.statistics)."""

from __future__ import annotations

import numpy as np
import pytest

from hsv_env.analysis import statistics as st


def test_wilson_interval_published_values() -> None:
    # Wilson score intervals (e.g. Newcombe 1998, Table I; Brown, Cai & DasGupta 2001)
    assert st.wilson_ci(8, 10) == pytest.approx((0.4902, 0.9433), abs=5e-5)
    assert st.wilson_ci(0, 10) == pytest.approx((0.0, 0.2775), abs=5e-5)
    assert st.wilson_ci(10, 10) == pytest.approx((0.7225, 1.0), abs=5e-5)
    assert st.wilson_ci(81, 263) == pytest.approx((0.2553, 0.3662), abs=5e-5)
    with pytest.raises(ValueError, match="successes"):
        st.wilson_ci(11, 10)


def test_paired_difference_hand_computation() -> None:
    x = np.array([1.0, 2.0, 3.0, 4.0, 6.0])
    y = np.array([0.5, 2.5, 2.0, 4.0, 5.0])
    d = st.paired_difference(x, y, n_resamples=500)
    assert d["n"] == 5
    assert d["mean"] == pytest.approx(np.mean([0.5, -0.5, 1.0, 0.0, 1.0]))
    lo, hi = d["ci"]
    assert -0.5 <= lo <= d["mean"] <= hi <= 1.0


def test_paired_interval_matches_normal_theory_on_a_large_sample() -> None:
    rng = np.random.default_rng(1)
    y = rng.lognormal(0.0, 1.0, 4000)
    diff = rng.normal(-0.05, 0.3, 4000)
    d = st.paired_difference(y + diff, y, n_resamples=4000)
    se = diff.std(ddof=1) / np.sqrt(diff.size)
    assert d["ci"] == pytest.approx(
        (diff.mean() - 1.96 * se, diff.mean() + 1.96 * se), abs=0.25 * se
    )


def test_pairing_decides_where_unpaired_intervals_overlap() -> None:
    rng = np.random.default_rng(2)
    y = rng.lognormal(-3.0, 1.0, 250)  # a heavy-tailed error, as the suite's
    x = y * 0.97  # 3 % better on every episode
    ux, uy = st.bootstrap_ci(x), st.bootstrap_ci(y)
    assert not st.separated(ux, uy)  # unpaired: a tie
    d = st.paired_difference(x, y)
    assert d["ci"][1] < 0 and st.verdict(d["ci"]) == "better"
    assert st.verdict(st.paired_difference(y, x)["ci"]) == "worse"
    assert st.verdict(st.paired_difference(y, y)["ci"]) == "tie"


def test_probability_of_improvement_counts_ties_half() -> None:
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 0.1])
    y = np.array([2.0, 2.0, 1.0, 5.0, 5.0, 0.3])
    # x < y: 1, tie: ½, x > y: 0  ->  (1 + ½ + 0 + 1 + ½ + 1) / 6
    p = st.probability_of_improvement(x, y, n_resamples=500)
    assert p["p"] == pytest.approx(4.0 / 6.0)
    assert 0.0 <= p["ci"][0] <= p["p"] <= p["ci"][1] <= 1.0
    assert st.probability_of_improvement(y, x)["p"] == pytest.approx(2.0 / 6.0)
    assert st.probability_of_improvement(x, x)["p"] == 0.5
    assert st.probability_of_improvement(x, x)["ci"] == (0.5, 0.5)


def test_several_runs_pool_against_the_reference_on_the_same_episodes() -> None:
    y = np.array([1.0, 2.0, 3.0, 4.0])
    x = np.array([[0.5, 2.0, 3.5, 3.0], [1.5, 1.0, 2.0, 4.0]])  # 2 runs x 4 episodes
    d = st.paired_difference(x, y, n_resamples=300)
    assert d["mean"] == pytest.approx(np.mean(x - y))
    p = st.probability_of_improvement(x, y, n_resamples=300)
    assert p["p"] == pytest.approx(np.mean((x < y) + 0.5 * (x == y)))
    # NaN episodes drop out of every pair
    xn = x.copy()
    xn[1, 3] = np.nan
    assert st.paired_difference(xn, y)["n"] == 3
    with pytest.raises(ValueError, match="same episodes"):
        st.paired_difference(x, y[:3])


def test_stratified_mean_interval_keeps_every_run() -> None:
    # two runs whose episodes are constant within the run: resampling episodes within each run
    # leaves the pooled mean unchanged, so the stratified interval collapses onto it
    s = np.array([[1.0] * 50, [3.0] * 50])
    assert st.stratified_mean_ci(s, n_resamples=300) == pytest.approx((2.0, 2.0))


def _records(name: str, values: np.ndarray, success: np.ndarray | None = None) -> list[dict]:
    sev = ["mild"] * len(values)
    ok = np.ones(len(values), bool) if success is None else success
    return [{"id": f"e{i}", "severity": s, "success": bool(o), "metrics": {"rms_after_onset": float(v)}}
            for i, (s, v, o) in enumerate(zip(sev, values, ok, strict=True))]  # fmt: skip


def test_paired_table_rows() -> None:
    rng = np.random.default_rng(3)
    ref = rng.lognormal(-3, 0.5, 40)
    oracle = ref * 0.5
    better = ref * 0.9
    worse = ref * 1.2
    tied = ref + rng.normal(0, 1e-3, 40)
    fails = np.ones(40, bool)
    fails[:4] = False
    res = {"tsmc": _records("tsmc", ref), "a": _records("a", better, fails), "b": _records("b", worse),
           "c": _records("c", tied), "oracle": _records("oracle", oracle)}  # fmt: skip
    rows = st.paired_table(res, "tsmc", "oracle", groups=["nominal", "mild"], n_resamples=500)
    assert [r["entry"] for r in rows] == ["tsmc", "a", "b", "c", "oracle"]  # nominal: no episodes
    by = {r["entry"]: r for r in rows}
    assert by["tsmc"]["verdict"] == "reference" and by["tsmc"]["diff"] == 0.0
    assert by["a"]["verdict"] == "better" and by["b"]["verdict"] == "worse"
    assert by["c"]["verdict"] == "tie"
    assert by["oracle"]["verdict"] == "floor" and by["oracle"]["excess"] == 0.0
    assert by["a"]["diff"] == pytest.approx(np.mean(better - ref))
    assert by["a"]["excess"] == pytest.approx(np.mean(better - oracle))
    assert by["b"]["p_better"] == 0.0 and by["a"]["p_better"] == 1.0
    assert (by["a"]["successes"], by["a"]["trials"]) == (36, 40)
    assert by["a"]["success_ci"] == pytest.approx(st.wilson_ci(36, 40))
    md = st.paired_markdown(rows, ["nominal", "mild"])
    assert "oracle (floor, not ranked)" in md and "tsmc (reference)" in md
    assert md.count("\n| ") == 6  # header + 5 entries
    with pytest.raises(ValueError, match="reference"):
        st.paired_table(res, "nope", groups=["mild"])


def test_markdown_is_the_one_formatter() -> None:
    rows = [
        {"severity": "mild", "x": 1.0, "episodes": 3},
        {"severity": "severe", "x": 2.0, "episodes": 3},
    ]
    md = st.markdown(rows, [("x", lambda r: f"{r['x']:.1f}")], groups=["severe", "mild"])
    assert md.index("**severe**") < md.index("**mild**")
    assert "| 2.0 |" in md and "|---|" in md
    assert st.fmt_ci(0.01234, (0.01, 0.015), 3, signed=True) == "+0.012 [+0.010, +0.015]"
    assert st.fmt_ci(float("nan")) == "–"


def test_campaign_and_evaluate_tables_use_the_one_formatter() -> None:
    from hsv_env import evaluation as ev
    from hsv_env import monte_carlo as mc

    rng = np.random.default_rng(4)
    res = [{"severity": "mild", "id": f"e{i}", "success": True,
            "metrics": {m: float(v) for m, v in zip(ev.METRICS, rng.lognormal(-3, 0.5, len(ev.METRICS)), strict=True)}}
           for i in range(30)]  # fmt: skip
    rows = st.group_table(res, list(ev.METRICS), ev.SEVERITIES, controller="TSMC")
    md = mc.to_markdown(rows)
    r = rows[0]
    cell = st.fmt_ci(
        r["rms_after_onset_mean"],
        (r["rms_after_onset_mean_ci_low"], r["rms_after_onset_mean_ci_high"]),
        3,
    )
    assert cell in md and "**mild** (30 episodes per controller)" in md
    assert "| " + " | ".join(h for h, _ in ev.SUMMARY_COLUMNS) + " |" in md
    assert md.count("| TSMC |") == 1
    # evaluate's pooled table: a metric undefined everywhere shows the formatter's dash, not "nan"
    pooled = {"controller": "ppo", "severity": "nominal", "runs": 3, "episodes": 10, "success_rate": 1.0,
              "rms_after_onset_mean": float("nan"), "rms_after_onset_mean_ci": [float("nan")] * 2,
              "rms_after_onset_iqm": 0.01234, "rms_after_onset_iqm_ci": [0.01, 0.015],
              "rms_after_onset_p95": 0.02, "control_variation_mean": 0.1}  # fmt: skip
    out = ev.pooled_markdown([pooled])
    assert "| ppo | nominal | 3 × 10 | 100 | – | 0.0123 [0.0100, 0.0150] | 0.0200 | 0.100 |" in out
    assert "nan" not in out


def test_flown_pairs_take_the_episodes_both_entries_fly() -> None:
    """The faults headline (docs/benchmark.md §3.2): success over every episode, the paired
    difference (combined and per axis) and the excess over the floor only over the episodes both
    entries fly, with their number, against a hand computation."""
    ok = {"ref": [1, 1, 1, 0, 1, 1], "a": [1, 0, 1, 1, 1, 1], "floor": [1, 1, 1, 1, 0, 1]}
    err = {"ref": [2.0, 3.0, 1.0, 9.0, 4.0, 2.5], "a": [1.0, 8.0, 1.5, 0.5, 3.0, 2.0],
           "floor": [0.5, 0.5, 0.5, 0.5, 7.0, 0.5]}  # fmt: skip
    q = {n: [2.0 * v for v in e] for n, e in err.items()}

    def rec(n: str, i: int) -> dict:
        return {"id": f"e{i}", "fault": "stuck", "success": bool(ok[n][i]),
                "metrics": {"rms_after_onset": err[n][i], "rms_after_onset_p": 0.0,
                            "rms_after_onset_q": q[n][i], "rms_after_onset_r": err[n][i] ** 2}}  # fmt: skip

    results = {n: [rec(n, i) for i in range(6)] for n in ok}
    rows = st.paired_table(results, "ref", "floor", groups=["stuck"], group_key="fault",
                           n_resamples=200, flown_pairs=True, axes=st.AFTER_ONSET_AXES)  # fmt: skip
    by = {r["entry"]: r for r in rows}
    a, ref = by["a"], by["ref"]
    both = [0, 2, 4, 5]  # a fails e1, the reference e3
    assert a["pairs"] == 4 and ref["pairs"] == 5
    assert a["successes"] == 5 and a["trials"] == 6  # success over every episode
    d = [err["a"][i] - err["ref"][i] for i in both]
    assert a["diff"] == pytest.approx(np.mean(d))
    assert a["pair_mean"] == pytest.approx(np.mean([err["a"][i] for i in both]))
    assert a["pair_ref_mean"] == pytest.approx(np.mean([err["ref"][i] for i in both]))
    assert a["diff_rms_after_onset_q"] == pytest.approx(2.0 * np.mean(d))
    assert a["diff_rms_after_onset_p"] == 0.0
    assert a["diff_rms_after_onset_r"] == pytest.approx(
        np.mean([err["a"][i] ** 2 - err["ref"][i] ** 2 for i in both]))  # fmt: skip
    assert a["p_better"] == pytest.approx(np.mean([x < 0 for x in d]))
    # the excess over the floor: the episodes a and the floor both fly (not e1, not e4)
    ex = [0, 2, 3, 5]
    assert a["excess_pairs"] == 4
    assert a["excess"] == pytest.approx(np.mean([err["a"][i] - err["floor"][i] for i in ex]))
    # the unpaired mean keeps every episode; without flown_pairs the pairs are every episode
    assert a["mean"] == pytest.approx(np.mean(err["a"]))
    plain = {r["entry"]: r for r in st.paired_table(results, "ref", "floor", groups=["stuck"],
                                                    group_key="fault", n_resamples=200)}  # fmt: skip
    assert plain["a"]["diff"] == pytest.approx(np.mean(np.subtract(err["a"], err["ref"])))
    assert "pairs" not in plain["a"]
    md = st.flown_paired_markdown(rows, ["stuck"], "fault", {"stuck": "stuck elevon"})
    assert "**stuck elevon** (6 episodes;" in md and "| 5 flown |" in md
    assert md.splitlines()[2].startswith("| entry | success % [95 % Wilson] | pairs |")
    # no episode that both fly: NaN, not an error
    never = {**results, "a": [{**r, "success": False} for r in results["a"]]}
    r0 = next(r for r in st.paired_table(never, "ref", None, groups=["stuck"], group_key="fault",
                                         n_resamples=200, flown_pairs=True) if r["entry"] == "a")  # fmt: skip
    assert r0["pairs"] == 0 and np.isnan(r0["diff"]) and r0["verdict"] == "tie"
