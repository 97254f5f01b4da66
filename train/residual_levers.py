"""Training-free levers of the shipped residual policy, paired against its base (TSMC+SMDO).

    nice python train/residual_levers.py --split tune [--per-severity 250] [--out runs/residual_levers]
    nice python train/residual_levers.py --split public --levers '["k=0.075"]'
    nice python train/residual_levers.py --split unseen --per-severity 250 --levers '["k=0.075"]'

Each lever flies the packaged ``ppo_residual`` weights with one change, on the Rust batch, and
is scored per severity by the paired difference of ``rms_after_onset`` (°/s) against
``tsmc_smdo`` on the same episodes (mean and 95 % bootstrap interval, ``hsv_env.analysis.statistics``;
negative: the lever is better):

- ``shipped``: the policy as it ships (k = 0.15, no gate, its base's gains pinned at training);
- ``pinned_base``: that base alone (TSMC+SMDO with the pinned gains, no residual);
- ``rebase``: the residual over TSMC+SMDO with today's ``realistic`` preset gains instead of the
  pinned ones (levers combine with ``+``: ``rebase+k=0.075``);
- ``k=K``: a smaller authority, clip(SMC + K·r) instead of 0.15·r;
- ``gate=TAU,LO,HI``: the error gate of :mod:`hsv_env.policies.gate` on the filtered residual,
  clip(SMC + g·k·r), g = 0 while the low-passed observed |e| (τ = TAU s) is ≤ LO °/s, 1 above
  HI °/s;
- ``pregate=TAU,LO,HI``: the same gate on π before the residual's low-pass (r ← r + β(g·π − r)),
  so that the correction ramps in through the filter (this script's own variant, not a config
  of the package);
- ``deadzone=D``: a dead zone on the filtered residual, clip(SMC + k·sign(r)·max(|r| − D, 0))
  (also this script's own).

Splits: ``tune`` is the tuning split (``hsv_env.suites``: seeds 800 000 + 1000·j + k), flown
inside a tuning context (a shipped suite is refused); the lever is chosen there, and only there
(:func:`choose`: among the levers that meet the target of :func:`meets_target`, the lowest
summed mean difference). ``public`` (the shipped
1 000-episode suite) and ``unseen`` (episodes drawn from the training distribution with seeds
700 000 + 1000·j + k) measure a chosen lever; they choose nothing. Writes ``<out>/<split>.json``
and prints a Markdown table.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

SEVERITIES = ("nominal", "mild", "moderate", "severe")
REFERENCE = "tsmc_smdo"
DEFAULT_LEVERS = [
    "shipped",
    "pinned_base",
    *[f"k={k}" for k in (0.125, 0.1, 0.09, 0.075, 0.06, 0.05)],
    *[
        f"gate={t},{lo},{lo + w:g}"
        for t in (0.05, 0.2, 0.5)
        for lo in (0.05, 0.07, 0.09, 0.12)
        for w in (0.03, 0.1)
    ],
    *[
        f"pregate={t},{lo},{hi}"
        for t, lo, hi in ((0.5, 0.05, 0.15), (0.5, 0.09, 0.19), (1.0, 0.04, 0.09))
    ],
    *[f"deadzone={d}" for d in (0.05, 0.1, 0.2, 0.3)],
    "rebase",
    *[f"rebase+k={k}" for k in (0.1, 0.075, 0.05, 0.04, 0.03, 0.025, 0.02, 0.015, 0.01)],
    "rebase+gate=0.5,0.07,0.17",
    "rebase+gate=0.2,0.05,0.15",
    "rebase+k=0.05+gate=0.5,0.03,0.08",
    "rebase+k=0.075+pregate=1.0,0.04,0.09",
    "rebase+deadzone=0.2",
]


def _policy(lever: str) -> Any:
    """The shipped residual with ``lever`` applied (several joined by ``+``)."""
    from hsv_env import controllers
    from hsv_env.policies import LearnedPolicy, load, pipeline

    base = load("ppo_residual")
    cfg = json.loads(json.dumps(base.config))
    res = cfg["residual"]
    if lever == "shipped":
        return base
    if lever == "pinned_base":
        return controllers.make(res["base"], preset=res["preset"], **res["gains"])
    kind = ""
    nums: list[float] = []
    for part in lever.split("+"):
        name, _, arg = part.partition("=")
        vals = [float(x) for x in arg.split(",")] if arg else []
        if name == "rebase":
            res["gains"] = controllers.make(res["base"], preset=res["preset"]).gains()
        elif name == "k":
            res["k"] = vals[0]
        elif name in ("gate", "pregate"):
            res["gate"] = {"tau": vals[0], "lo": vals[1], "hi": vals[2]}
        elif name != "deadzone":
            raise SystemExit(f"--levers: unknown lever {part!r}")
        if name in ("pregate", "deadzone"):
            kind, nums = name, vals
    pol = LearnedPolicy(base.model, cfg, base.obs_norm)
    if kind:
        d = nums[0] if kind == "deadzone" else 0.0

        class Base(pipeline.ResidualBase):
            def apply(self, base_action: np.ndarray, policy_action: np.ndarray) -> np.ndarray:
                pi = np.clip(np.asarray(policy_action, dtype=np.float64), -1.0, 1.0)
                if kind == "pregate":
                    assert self.gate is not None
                    self.r = self.r + self.beta * (self.gate.value()[:, None] * pi - self.r)
                    return np.clip(base_action + self.k * self.r, -1.0, 1.0)
                self.r = self.r + self.beta * (pi - self.r)
                r = np.sign(self.r) * np.maximum(np.abs(self.r) - d, 0.0)
                return np.clip(base_action + self.k * r, -1.0, 1.0)

        class Variant(LearnedPolicy):
            def batched(self, n: int) -> LearnedPolicy:
                return Variant(
                    self.model, self.config, self.obs_norm, n=n, algorithm=self.algorithm
                )

            def _ensure(self, n: int) -> Any:
                if self._state is None or self._state[0] != n:
                    feats, _ = super()._ensure(n)
                    self._state = (n, feats, Base(self.residual, n, per_env_reset=False))
                return self._state[1], self._state[2]

        pol = Variant(base.model, cfg, base.obs_norm)
    return pol


def meets_target(row: dict[str, Any]) -> bool:
    """The target of a residual that never hurts: on nominal and mild not worse than the
    reference (the paired interval contains zero or lies below it, and P(better) ≥ ½), on
    moderate and severe better (the interval lies below zero)."""
    calm = all(row[s]["ci"][0] <= 0.0 and row[s]["p_better"] >= 0.5 for s in SEVERITIES[:2])
    return calm and all(row[s]["ci"][1] < 0.0 for s in SEVERITIES[2:])


def choose(rows: list[dict[str, Any]]) -> str:
    """Among the levers that meet the target, the one with the lowest sum over severities of the
    mean differences; when none does, the one with the smallest worst mean difference."""
    ok = [r for r in rows if meets_target(r)]
    if ok:
        return str(min(ok, key=lambda r: sum(r[s]["mean"] for s in SEVERITIES))["lever"])
    return str(min(rows, key=lambda r: r["worst"])["lever"])


def _print_table(split: str, n: int, rows: list[dict[str, Any]]) -> None:
    """The levers' table (markdown): per severity the paired difference to the reference."""
    print(f"_Split `{split}`, {n} episodes; paired difference of rms_after_onset "
          f"(°/s) against {REFERENCE}, mean [95 % CI], P(better)_\n")  # fmt: skip
    print(
        "| lever | "
        + " | ".join(SEVERITIES)
        + " | target | failures | control variation (°/step) |"
    )
    print("|---|" + "---|" * (len(SEVERITIES) + 3))
    for r in rows:
        cells = [f"{r[s]['mean']:+.4f} [{r[s]['ci'][0]:+.4f}, {r[s]['ci'][1]:+.4f}], {r[s]['p_better']:.2f}"
                 for s in SEVERITIES]  # fmt: skip
        met = "met" if r["meets_target"] else "missed"
        print(
            f"| `{r['lever']}` | "
            + " | ".join(cells)
            + f" | {met} | {r['failures']} | {r['control_variation']:.3f} |"
        )


def main(argv: list[str] | None = None) -> int:
    import torch

    from hsv_env import entries, tuning
    from hsv_env import evaluation as ev
    from hsv_env.analysis import statistics
    from hsv_env.suites import build

    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.splitlines()[0])
    p.add_argument("--split", choices=("tune", "public", "unseen"), default="tune")
    p.add_argument(
        "--per-severity", type=int, default=250, help="episodes per severity (tune, unseen)"
    )
    p.add_argument("--levers", help="JSON list of levers (default: the grid of the module doc)")
    p.add_argument("--out", type=Path, default=Path("runs/residual_levers"))
    a = p.parse_args(argv)
    torch.set_num_threads(1)
    levers = json.loads(a.levers) if a.levers else DEFAULT_LEVERS
    if a.split == "tune":
        suite = build("tune", a.per_severity)
        ctx: Any = tuning.tuning("train/residual_levers.py")
    elif a.split == "public":
        suite = ev.load_suite("public")
        ctx = contextlib.nullcontext()
    else:
        suite = ev.draw_suite(
            {"conditions": "realistic"}, a.per_severity, ev.UNSEEN_SEED_BASE, "unseen"
        )
        ctx = contextlib.nullcontext()

    def rms(res: list[Any]) -> dict[str, np.ndarray]:
        return {s: np.array([r.metrics["rms_after_onset"] for r in res if r.severity == s])
                for s in SEVERITIES}  # fmt: skip

    rows = []
    with ctx:
        ref_res = ev.run_suite(entries.make(REFERENCE), suite)
        ref = rms(ref_res)
        for lever in levers:
            res = ev.run_suite(_policy(lever), suite)
            x = rms(res)
            row: dict[str, Any] = {"lever": lever, "failures": sum(not r.success for r in res),
                                   "control_variation": float(np.mean([r.metrics["control_variation"] for r in res]))}  # fmt: skip
            for s in SEVERITIES:
                d = statistics.paired_difference(x[s], ref[s])
                pb = statistics.probability_of_improvement(x[s], ref[s])
                row[s] = {"n": d["n"], "mean": d["mean"], "ci": list(d["ci"]), "p_better": pb["p"],
                          "verdict": statistics.verdict(d["ci"]), "rms": float(np.mean(x[s])),
                          "reference_rms": float(np.mean(ref[s]))}  # fmt: skip
            row["worst"] = max(row[s]["mean"] for s in SEVERITIES)
            rows.append(row)
            print(
                lever, " ".join(f"{s} {row[s]['mean']:+.5f}" for s in SEVERITIES), file=sys.stderr
            )
    out: dict[str, Any] = {"split": a.split, "episodes": len(suite["episodes"]), "reference": REFERENCE,
                           "levers": rows}  # fmt: skip
    for r in rows:
        r["meets_target"] = meets_target(r)
    if a.split == "tune":
        out["chosen"] = choose(rows)
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / f"{a.split}.json").write_text(json.dumps(out, indent=1))
    _print_table(a.split, len(suite["episodes"]), rows)
    if "chosen" in out:
        print(f"\nchosen (meets the target, lowest summed mean difference): {out['chosen']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
