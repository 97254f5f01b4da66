"""The paper's Figure 8/9-style comparison: ``python -m hsv_env.compare --scenario paper``.

Runs one fixed moderate scenario — a step shift r̄ = [0.5, 0.1, 0.1] m at t0 = 3 s while
tracking sine references (2, 1, 0.5 °/s at 0.2 Hz) — with TSMC, TSMC + RBF and TSMC + SMDO (and,
with ``--with-ppo``, the shipped PPO policy), under the ``ideal`` conditions of the paper unless
``--conditions realistic`` is given, and writes p, q, r tracking, the rate errors, δa, δe,
δr and the shift to a PNG, the time histories to a CSV (the columns of
`hsv_env.evaluation.TRACKING_COLUMNS`, SI units) and the metrics to stdout.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from .. import controllers
from .. import evaluation as ev
from ..analysis.figures import LABELS, onset_of, tracking_figure
from ..policies import load
from ._common import ArgumentParser, HelpFormatter, Outputs, UsageError, run, writable_file

#: The fixed scenario of the comparison (a moderate-severity episode).
PAPER_SCENARIO: dict[str, Any] = {
    "id": "paper",
    "severity": "moderate",
    "options": {
        "severity": "moderate",
        "shift": {"profile": "step", "vector": [0.5, 0.1, 0.1], "onset": 3.0},
        "reference": {
            "kind": "sine",
            "amplitude": [2.0, 1.0, 0.5],
            "frequency": [0.2, 0.2, 0.2],
            "phase": [0.0, 0.0, 0.0],
        },  # fmt: skip
        "episode_seed": 0,
    },
}
SCENARIOS = {"paper": PAPER_SCENARIO}


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.compare", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(
        prog="python -m hsv_env.compare", description=__doc__.splitlines()[0],
        formatter_class=HelpFormatter,
    )  # fmt: skip
    p.add_argument("--scenario", choices=sorted(SCENARIOS), default="paper",
                   help="the fixed scenario to fly (python -m hsv_env.scenario flies any other)")  # fmt: skip
    p.add_argument("--out", type=Path, default=Path("."), metavar="DIR",
                   help="output folder for compare_<scenario>.png (tracking, error panels, commands "
                        "and shift) and compare_<scenario>.csv (time histories, SI units)")  # fmt: skip
    p.add_argument("--conditions", choices=("ideal", "realistic"), default="ideal",
                   help="condition set of docs/benchmark.md §2: ideal is the paper's setting, "
                        "realistic adds the corridor, model error and sensor noise")  # fmt: skip
    p.add_argument("--with-ppo", action="store_true",
                   help="also fly the shipped PPO policy (needs the train extra)")  # fmt: skip
    a = p.parse_args(argv)
    if a.out.exists() and not a.out.is_dir():
        raise UsageError(f"--out: {a.out} is a file; --out names a folder")
    png = a.out / f"compare_{a.scenario}.png"
    csv_path = png.with_suffix(".csv")
    writable_file(png, "--out")  # both outputs checked before anything is flown or written
    writable_file(csv_path, "--out")
    base = SCENARIOS[a.scenario]
    ep = {**base, "options": {**base["options"], "conditions": a.conditions}}
    policies: dict[str, Any] = {n: controllers.make(n) for n in controllers.NAMES}
    if a.with_ppo:
        policies["ppo"] = load()
    hist = {n: ev.run_episode(pol, ep, record=True) for n, pol in policies.items()}
    with Outputs() as out:  # both files, or neither
        tracking_figure(
            hist, out.path(png, "--out"),
            "Rate tracking with a step centroid shift r = [0.5, 0.1, 0.1] m at 3 s",
            onset_of(ep["options"]),
        )  # fmt: skip
        ev.write_tracking_csv(hist, out.path(csv_path, "--out"))
    print(
        "| controller | success | RMS (deg/s) | RMS p / q / r (deg/s) | control variation (deg/step) |"
    )
    print("|---|---|---|---|---|")
    for n, res in hist.items():
        m = res.metrics
        print(f"| {LABELS.get(n, n)} | {res.success} | {m['rms']:.3f} | {m['rms_p']:.3f} / "
              f"{m['rms_q']:.3f} / {m['rms_r']:.3f} | {m['control_variation']:.3f} |")  # fmt: skip
    print(f"wrote {png} and {csv_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
