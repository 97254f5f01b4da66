"""The targets of a learned controller on the ``faults`` suite, per fault kind, from a bench run.

    nice python -m hsv_env.bench --suite faults --controllers tsmc_smdo indi oracle ppo_residual \\
        --reference tsmc_smdo --policy runs/ppo_residual_faults_s1 --out bench_out/faults_residual
    python train/faults_report.py bench_out/faults_residual --entry runs/ppo_residual_faults_s1

reads ``<bench out>/episodes.csv`` and the packaged ``faults`` suite (the fault kind of each
episode) and prints, per fault kind, a Markdown table of each entry's

- success % with its 95 % Wilson interval on the episodes the oracle flies (the target: 100 %);
- mean ``rms_after_onset`` (°/s) and the paired difference to each baseline (``--baselines``,
  default TSMC+SMDO and INDI) on the episodes both fly past the onset: mean, 95 % bootstrap
  interval (:func:`hsv_env.analysis.statistics.paired_difference`) and the relative change of the mean
  (the target: at least 20 % below the best non-oracle baseline, the interval below zero);
- the share of the gap between the best baseline and the oracle that ``--entry`` closes (the
  moonshot: half), stated as "no gap" where the oracle's mean is not below the baseline's.

``--split BASELINE`` also prints, per fault kind, where the entry's gain over ``BASELINE`` sits
(on the episodes both fly): the share of the baseline's summed error in its worst tenth of
episodes, the entry's relative change there and on the rest, their median initial altitude and
share of delayed episodes against the kind's, and the paired difference per delay.

``--json PATH`` also writes the figures.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from hsv_env.analysis import statistics as st
from hsv_env.evaluation import load_suite

METRIC = "rms_after_onset"


def _read(path: Path) -> dict[str, dict[str, dict[str, Any]]]:
    """controller -> episode id -> {success, rms_after_onset}."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    with path.open() as f:
        for row in csv.DictReader(f):
            v = row[METRIC]
            out.setdefault(row["controller"], {})[row["id"]] = {
                "success": row["success"] == "True",
                METRIC: float(v) if v not in ("", "nan") else math.nan,
            }
    return out


def report(
    episodes_csv: Path, entry: str, baselines: list[str], oracle: str = "oracle"
) -> dict[str, Any]:
    """The per-kind figures (see the module's docstring)."""
    data = _read(episodes_csv)
    for name in (entry, *baselines, oracle):
        if name not in data:
            raise SystemExit(f"{episodes_csv}: no controller {name!r} (have {', '.join(data)})")
    kinds: dict[str, list[str]] = {}
    for e in load_suite("faults")["episodes"]:
        kinds.setdefault(e["options"]["fault"]["kind"], []).append(e["id"])
    entries = [entry, *baselines, oracle]
    out: dict[str, Any] = {}
    for kind, ids in kinds.items():
        flown = [i for i in ids if data[oracle][i]["success"]]
        rows: dict[str, Any] = {}
        means = {n: float(np.nanmean([data[n][i][METRIC] for i in ids])) for n in entries}
        for n in entries:
            s = sum(data[n][i]["success"] for i in flown)
            lo, hi = st.wilson_ci(s, len(flown))
            row: dict[str, Any] = {
                "success_where_oracle_flies": [s, len(flown)],
                "success_pct": 100.0 * s / len(flown),
                "success_ci_pct": [100.0 * lo, 100.0 * hi],
                "mean": means[n],
            }
            x = [data[n][i][METRIC] for i in ids]
            for b in baselines:
                if b == n:
                    continue
                d = st.paired_difference(x, [data[b][i][METRIC] for i in ids])
                row[f"vs_{b}"] = {
                    "n": d["n"],
                    "mean": d["mean"],
                    "ci": list(d["ci"]),
                    "relative_pct": 100.0 * d["mean"] / means[b],
                }
            rows[n] = row
        best = min(baselines, key=lambda b: means[b])
        gap = means[best] - means[oracle]
        closed = (means[best] - means[entry]) / gap if gap > 0 else None
        out[kind] = {"episodes": len(ids), "oracle_flies": len(flown), "best_baseline": best,
                     "oracle_gap": gap, "gap_closed": closed, "rows": rows}  # fmt: skip
    return out


def split(episodes_csv: Path, entry: str, baseline: str) -> str:
    """Where ``entry``'s gain over ``baseline`` sits, per fault kind (see the module's docstring)."""
    rows: dict[str, dict[str, dict[str, str]]] = {}
    with episodes_csv.open() as f:
        for row in csv.DictReader(f):
            rows.setdefault(row["controller"], {})[row["id"]] = row
    suite = {e["id"]: e for e in load_suite("faults")["episodes"]}
    lines = [f"\nWhere {entry}'s gain over {baseline} sits (episodes both fly):\n",
             "| fault kind | worst tenth's share of the baseline's error | change on it | change on the rest "
             "| median h0, worst tenth / all (km) | delayed, worst tenth / all | per delay: Δ (relative), P(better) |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    kinds = sorted({e["options"]["fault"]["kind"] for e in suite.values()})
    for kind in kinds:
        ids = [i for i, e in suite.items() if e["options"]["fault"]["kind"] == kind
               and rows[baseline][i]["success"] == "True" and rows[entry][i]["success"] == "True"]  # fmt: skip
        b = np.array([float(rows[baseline][i][METRIC]) for i in ids])
        x = np.array([float(rows[entry][i][METRIC]) for i in ids])
        h0 = np.array([suite[i]["options"]["initial"]["altitude"] for i in ids]) / 1e3
        delay = np.array([suite[i]["options"]["delay"] for i in ids])
        order = np.argsort(-b)
        top, rest = order[: len(order) // 10], order[len(order) // 10 :]
        per_delay = []
        for d in sorted(set(delay.tolist())):
            m = delay == d
            per_delay.append(f"{d}: {(x[m] - b[m]).mean():+.4f} ({(x[m] - b[m]).sum() / b[m].sum():+.1%}), "
                             f"{np.mean(x[m] < b[m]):.2f}")  # fmt: skip
        lines.append(
            f"| {kind} | {b[top].sum() / b.sum():.2f} | {(x[top] - b[top]).sum() / b[top].sum():+.1%} | "
            f"{(x[rest] - b[rest]).sum() / b[rest].sum():+.1%} | {np.median(h0[top]):.1f} / "
            f"{np.median(h0):.1f} | {np.mean(delay[top] > 0):.2f} / {np.mean(delay > 0):.2f} | "
            f"{'; '.join(per_delay)} |"
        )
    return "\n".join(lines)


def markdown(figures: dict[str, Any], entry: str, baselines: list[str]) -> str:
    lines = []
    for kind, f in figures.items():
        lines.append(
            f"\n**{kind}** ({f['episodes']} episodes, the oracle flies {f['oracle_flies']}; "
            f"best baseline {f['best_baseline']})\n"
        )
        head = "| entry | success % where the oracle flies [95 % Wilson] | mean rms_after_onset (°/s) |"
        head += "".join(f" paired Δ vs {b} [95 % CI] (relative) |" for b in baselines)
        lines += [head, "|---" * (3 + len(baselines)) + "|"]
        for n, r in f["rows"].items():
            s, m = r["success_where_oracle_flies"], r["success_ci_pct"]
            cells = [f"{n}", f"{r['success_pct']:.1f} ({s[0]}/{s[1]}) [{m[0]:.1f}, {m[1]:.1f}]",
                     f"{r['mean']:.4f}"]  # fmt: skip
            for b in baselines:
                d = r.get(f"vs_{b}")
                cells.append(
                    "–"
                    if d is None
                    else f"{d['mean']:+.4f} [{d['ci'][0]:+.4f}, "
                    f"{d['ci'][1]:+.4f}] ({d['relative_pct']:+.1f} %)"
                )
            lines.append("| " + " | ".join(cells) + " |")
        closed = f["gap_closed"]
        lines.append(
            f"\nGap best baseline − oracle: {f['oracle_gap']:+.4f} °/s; "
            + (
                "no gap to close (the oracle is not better)"
                if closed is None
                else f"{entry} closes {100.0 * closed:.0f} % of it"
            )  # fmt: skip
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.splitlines()[0])
    p.add_argument("bench_out", type=Path, help="a bench run's output folder (episodes.csv)")
    p.add_argument("--entry", required=True, help="the learned entry, as the bench labels it")
    p.add_argument("--baselines", nargs="+", default=["tsmc_smdo", "indi"])
    p.add_argument("--json", type=Path, help="also write the figures here")
    p.add_argument("--split", metavar="BASELINE", help="also print where the gain over it sits")
    a = p.parse_args(argv)
    figures = report(a.bench_out / "episodes.csv", a.entry, a.baselines)
    print(markdown(figures, a.entry, a.baselines))
    if a.split:
        print(split(a.bench_out / "episodes.csv", a.entry, a.split))
    if a.json:
        a.json.write_text(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
