"""Retunes the ``realistic`` gain presets of the sliding-mode controllers on the tuning split.

    python -m hsv_env.train.gains --controllers tsmc tsmc_smdo tsmc_rbf [--per-severity 100] \\
        [--out runs/tune_gains]

Coordinate descent of [`hsv_env.tuning.tune_gains`][hsv_env.tuning.tune_gains] on the ``tune`` split (realistic
conditions, seeds 800000 + 1000·j + k: never a shipped suite), with the 1.5× gain-margin rule;
the whole run is a tuning context, so reading a shipped suite fails. Writes
``<out>/<controller>.json`` (start and final gains, scores, every candidate) and prints the
gains that moved. The presets themselves live in the core (``src/controllers``): copy the
moved gains there.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hsv_env.tuning import tune_gains, tuning

from ._common import ArgumentParser, HelpFormatter, names, run

#: The gains swept per controller (the laws' gains; the prefilter and structural keys stay).
KEYS = {
    "tsmc": ("gamma", "lambda_p", "lambda_q", "lambda_r", "k1_p", "k1_q", "k1_r", "k2_p", "k2_q"),
    "tsmc_smdo": ("lambda_p", "lambda_q", "lambda_r", "k1_p", "k1_q", "l_p", "l_q", "l_r", "eps0"),
    "tsmc_rbf": (
        "lambda_p",
        "lambda_q",
        "lambda_r",
        "k1_p",
        "beta",
        "kappa_p",
        "kappa_q",
        "gamma_w_p",
        "eta",
    ),
    "tsmc_rbf_fixed": ("gamma_w_p", "gamma_w_q", "gamma_w_r", "sigma"),
    "indi": ("k_p", "k_q", "k_r", "omega_n"),
}
#: The outer-loop gains of the two-loop attitude controllers (docs/attitude.md), tuned on the
#: attitude task's split ``attitude_tune`` over their inner loop's preset.
OUTER_KEYS = {
    "attitude_p:": ("outer_k_alpha", "outer_k_beta", "outer_k_mu", "outer_tau_d"),
    "attitude:": ("outer_k_alpha", "outer_k_beta", "outer_k_mu", "outer_k2_alpha",
                  "outer_k2_beta", "outer_k2_mu", "outer_tau_d"),
}  # fmt: skip
for _inner in ("tsmc", "tsmc_rbf", "tsmc_smdo", "indi"):
    for _law, _keys in OUTER_KEYS.items():
        KEYS[f"{_law}{_inner}"] = _keys
#: The tuning split of each controller: the attitude task's for the two-loop ones.
SPLITS = {name: "attitude_tune" if ":" in name else "tune" for name in KEYS}


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.train.gains", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m hsv_env.train.gains", description=__doc__.splitlines()[0],
                                formatter_class=HelpFormatter)  # fmt: skip
    p.add_argument(
        "--controllers",
        nargs="+",
        default=["tsmc", "tsmc_smdo", "tsmc_rbf"],
        metavar="NAME",
        help=f"controllers to retune, any of {', '.join(sorted(KEYS))}, space- or comma-separated",
    )
    p.add_argument(
        "--per-severity", type=int, default=100, metavar="N", help="tuning episodes per severity"
    )
    p.add_argument("--rounds", type=int, default=1, metavar="N", help="passes over the gains")
    p.add_argument("--out", type=Path, default=Path("runs/tune_gains"), metavar="DIR",
                   help="output folder, one <controller>.json each")  # fmt: skip
    a = p.parse_args(argv)
    a.controllers = names(a.controllers, "--controllers", sorted(KEYS))
    a.out.mkdir(parents=True, exist_ok=True)
    with tuning("python -m hsv_env.train.gains"):
        for name in a.controllers:
            r = tune_gains(name, KEYS[name], a.per_severity, rounds=a.rounds,
                           log=lambda m: print(m, file=sys.stderr, flush=True),
                           suite_name=SPLITS[name])  # fmt: skip
            (a.out / f"{name}.json").write_text(json.dumps(r, indent=1))
            s, f = r["start"], r["final"]
            print(f"{name}: score {s['score']:.5f} -> {f['score']:.5f} (rms_after_onset {s['rms']:.5f} -> "
                  f"{f['rms']:.5f} °/s, failures {int(s['failures'])} -> {int(f['failures'])} of {r['episodes']}); "
                  f"moved: {f['gains'] or 'nothing'}", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
