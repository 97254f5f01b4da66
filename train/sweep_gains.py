"""Grid sweeps of a controller's gains on tuning episodes, with the 1.5 × gain-margin rule on
worst-case references (the coordinate-descent tuner of the presets is ``python -m hsv_env.train.gains``).

    python train/sweep_gains.py --controller indi --per-severity 48 \\
        --grid '{"omega_n": [15, 20, 25, 30, 40], "k_p": [10, 20, 30]}' [--set '{"zeta": 0.7}'] \\
        [--margin-keys k_] [--out runs/tune_indi]

Tuning episodes: the ``tune`` split (:func:`hsv_env.tuning.tuning_episodes`, seeds 800 000 +
1000 · j + k for severity j and episode k) under ``--conditions realistic`` (the default), the same
seeds drawn under ``--conditions ideal`` for the ideal preset; never a shipped suite (a test set,
docs/benchmark.md §3.3), and the whole run is a tuning context, so reading one fails. Every
configuration of the grid (the Cartesian product of its lists,
over the gains of ``controllers.make(name).gains()``, on top of ``--set`` and the preset) flies
them on the Rust batch; it is scored by its success rate, then its mean ``rms_after_onset``
(°/s) over all episodes.

The margin rule of the sliding-mode presets (``src/controllers/tsmc.rs``): the chosen gains must
still succeed when every loop gain (the keys starting with a ``--margin-keys`` prefix) is
multiplied by 1.5, on worst-case references (sines starting with a full 3, 3, 1.5 °/s step,
phase π/2, frequencies 0.2, 0.35, 0.3 Hz, the largest the excursion caps allow) over the severe
tuning episodes, and the worst-case RMS (whole episode, the initial step included) of the scaled and the unscaled gains must agree within a
factor 1.3 (a loop near its stability edge shows as a growing error before it departs). Configurations are ranked by
success, then mean RMS; those within 1 % of the best RMS are ties, ranked by the lowest control
variation. The margin is checked down that ranking (at most ``--top`` of them) and the first
configuration that passes is chosen.

Writes ``<out>/summary.json`` and prints a table.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

#: First seed of the tuning range (:data:`hsv_env.suites.TUNING_SEED_MIN`; the shipped suites
#: stay below it).
TUNING_SEED_BASE = 800_000
SEVERITIES = ("nominal", "mild", "moderate", "severe")
#: The margin check fails when the worst-case RMS of the scaled and the unscaled loop differ by
#: more than this factor (a loop near its stability edge shows as a growing error before it
#: departs, at either gain).
MARGIN_RMS_RATIO = 1.3
#: Configurations within this ratio of the best mean RMS are ties, decided by the lowest control
#: variation (the sweeps' RMS differences of well under 1 % are below their sampling noise).
TIE_RMS_RATIO = 1.01
WORST_CASE_REFERENCE = {
    "kind": "sine",
    "amplitude": [3.0, 3.0, 1.5],
    "frequency": [0.2, 0.35, 0.3],
    "phase": [math.pi / 2] * 3,
}


def tuning_episodes(per_severity: int, conditions: str = "realistic") -> list[dict[str, Any]]:
    """Fully resolved tuning episodes (seed TUNING_SEED_BASE + 1000 s + k): the ``tune`` split
    under realistic conditions, the same seeds drawn under ``conditions`` otherwise."""
    from hsv_env.envs import HSVCentroidEnv
    from hsv_env.tuning import tuning_episodes as tune_split

    if conditions == "realistic":
        return list(tune_split(per_severity)["episodes"])

    out = []
    for s, severity in enumerate(SEVERITIES):
        env = HSVCentroidEnv(severity=severity, conditions=conditions)
        for k in range(per_severity):
            seed = TUNING_SEED_BASE + 1000 * s + k
            _, info = env.reset(seed=seed)
            out.append({"id": f"tune-{severity}-{k:03d}", "severity": severity, "seed": seed,
                        "options": info["scenario"]})  # fmt: skip
    return out


def worst_case(episodes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The severe episodes with the worst-case reference."""
    out = []
    for ep in episodes:
        if ep["severity"] == "severe":
            e = copy.deepcopy(ep)
            e["options"]["reference"] = dict(WORST_CASE_REFERENCE)
            e["id"] = ep["id"] + "-worst"
            out.append(e)
    return out


def score(
    name: str,
    preset: str,
    gains: dict[str, float],
    episodes: list[dict[str, Any]],
    metric: str = "rms_after_onset",
) -> dict[str, Any]:
    """Success rate and mean/median of ``metric`` (°/s), overall and per severity."""
    from hsv_env import controllers
    from hsv_env import evaluation as ev

    res = ev.run_batched(controllers.make(name, preset=preset, **gains), episodes)
    rms = np.array([r.metrics[metric] for r in res])
    ok = np.array([r.success for r in res])
    cv = np.array([r.metrics["control_variation"] for r in res])
    per = {}
    for sev in SEVERITIES:
        m = np.array([r.severity == sev for r in res])
        if m.any():
            per[sev] = {"success": float(ok[m].mean()), "rms_mean": float(rms[m].mean()),
                        "rms_median": float(np.median(rms[m]))}  # fmt: skip
    return {"success": float(ok.mean()), "rms_mean": float(rms.mean()), "cv_mean": float(cv.mean()),
            "failures": [r.id for r in res if not r.success], "per_severity": per}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.split("\n\n")[0])
    p.add_argument("--controller", default="indi")
    p.add_argument("--preset", default="realistic")
    p.add_argument("--conditions", default="realistic")
    p.add_argument("--per-severity", type=int, default=24)
    p.add_argument("--grid", default="{}", help="JSON object: gain -> list of values")
    p.add_argument("--set", default="{}", help="JSON object: gains fixed for every configuration")
    p.add_argument(
        "--margin-keys", nargs="*", default=["k_"], help="prefixes of the loop gains scaled by 1.5"
    )
    p.add_argument("--top", type=int, default=3, help="configurations checked for the margin")
    p.add_argument("--out", type=Path, default=None)
    a = p.parse_args(argv)
    from hsv_env.tuning import tuning

    with tuning("train/sweep_gains.py"):
        return _sweep(a)


def _sweep(a: argparse.Namespace) -> int:
    grid = json.loads(a.grid)
    fixed = json.loads(a.set)
    episodes = tuning_episodes(a.per_severity, a.conditions)
    worst = worst_case(episodes)
    keys = list(grid)
    rows = []
    for values in itertools.product(*(grid[k] for k in keys)) if keys else [()]:
        gains = {**fixed, **dict(zip(keys, values, strict=True))}
        r = score(a.controller, a.preset, gains, episodes)
        rows.append({"gains": gains, **r})
        print(f"{json.dumps(gains):60s} success {100 * r['success']:5.1f} % rms {r['rms_mean']:.4f} "
              f"cv {r['cv_mean']:.3f}", flush=True)  # fmt: skip
    rows.sort(key=lambda r: (-r["success"], r["rms_mean"]))
    # Ties (the best success, a mean RMS within TIE_RMS_RATIO of the best) go to the quietest
    # (lowest control variation); the margin is checked in that order.
    best = rows[0]
    tied = [
        r
        for r in rows
        if r["success"] == best["success"] and r["rms_mean"] <= TIE_RMS_RATIO * best["rms_mean"]
    ]
    order = sorted(tied, key=lambda r: r["cv_mean"]) + [r for r in rows if r not in tied]
    from hsv_env import controllers

    base = controllers.make(a.controller, preset=a.preset).gains()
    chosen = None
    for r in order[: a.top]:
        full = {**base, **r["gains"]}
        scaled = {
            k: v * 1.5 for k, v in full.items() if any(k.startswith(m) for m in a.margin_keys)
        }
        # the whole episode: the worst-case reference's initial step is what the margin is about
        nominal = score(a.controller, a.preset, r["gains"], worst, "rms")
        margin = score(a.controller, a.preset, {**r["gains"], **scaled}, worst, "rms")
        r["worst_case"] = {"x1": nominal, "x1.5": margin}
        lo, hi = sorted((nominal["rms_mean"], margin["rms_mean"]))
        r["margin_ok"] = (
            nominal["success"] == margin["success"] == 1.0 and hi <= MARGIN_RMS_RATIO * lo
        )
        print(f"margin {json.dumps(r['gains'])} (rms {r['rms_mean']:.4f}, cv {r['cv_mean']:.3f}): worst-case x1 "
              f"{100 * nominal['success']:.1f} % rms {nominal['rms_mean']:.4f}; x1.5 {100 * margin['success']:.1f} % "
              f"rms {margin['rms_mean']:.4f} -> {'ok' if r['margin_ok'] else 'FAILS'}", flush=True)  # fmt: skip
        if r["margin_ok"]:
            chosen = r
            break
    summary = {"controller": a.controller, "preset": a.preset, "conditions": a.conditions,
               "per_severity": a.per_severity, "seed_base": TUNING_SEED_BASE, "grid": grid, "set": fixed,
               "chosen": chosen, "rows": rows}  # fmt: skip
    if chosen is not None:
        print(
            "chosen:",
            json.dumps(chosen["gains"]),
            "per severity:",
            json.dumps(chosen["per_severity"]),
        )
    else:
        print("no configuration of the top passes the margin rule")
    if a.out is not None:
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "summary.json").write_text(json.dumps(summary, indent=1))
    return 0 if chosen is not None else 1


if __name__ == "__main__":
    raise SystemExit(main())
