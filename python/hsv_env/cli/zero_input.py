"""The zero-input response to a centroid shift (the paper's Figures 4–6):
``python -m hsv_env.zero_input``.

    python -m hsv_env.zero_input --shift 0.5 0 0 --profile step --onset 1 --duration 5 \\
        --csv out.csv --plot out.png
    python -m hsv_env.zero_input --paper            # Δx = 0.5, Δy = 0.1, Δz = 0.1 m, one figure each

The experiment, the CSV columns and the figure are [`hsv_env.open_loop`][hsv_env.open_loop]'s.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..open_loop import PAPER_CASES, PROFILES, plot, write_csv, zero_input_response
from ._common import (
    ArgumentParser,
    HelpFormatter,
    Outputs,
    UsageError,
    default_out,
    run,
    writable_file,
)


def _parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        prog="python -m hsv_env.zero_input",
        description="Zero-input response of the HSV to a centroid shift (surfaces held at trim).",
        formatter_class=HelpFormatter,
    )  # fmt: skip
    p.add_argument("--shift", nargs=3, type=float, metavar=("DX", "DY", "DZ"),
                   default=[0.5, 0.0, 0.0], help="shift vector r̄ (m)")  # fmt: skip
    p.add_argument(
        "--profile", choices=PROFILES, default="step", help="shift profile from the onset on"
    )
    p.add_argument("--onset", type=float, default=1.0, metavar="T0", help="onset t0 (s)")
    p.add_argument("--duration", type=float, default=5.0, metavar="T",
                   help="length T (s), a multiple of 0.01 s")  # fmt: skip
    p.add_argument("--ramp-time", type=float, default=1.0, help="ramp duration (s), ramp profile")
    p.add_argument("--frequency", type=float, default=0.5, help="sine frequency (Hz), sine profile")
    p.add_argument("--kappa", type=float, default=0.05,
                   help="shift mass fraction κ in (0, 1] (dimensionless)")  # fmt: skip
    p.add_argument("--substeps", type=int, default=2, help="RK4 sub-steps per 10 ms control step")
    p.add_argument("--csv", type=Path, metavar="CSV",
                   help="write the time history here, SI units (default: no CSV; with --paper, "
                        "one file per case with _dx/_dy/_dz before the suffix)")  # fmt: skip
    p.add_argument("--plot", type=Path, metavar="PNG",
                   help="write the figure here (default: no figure; with --paper, one per case)")  # fmt: skip
    p.add_argument("--paper", action="store_true",
                   help="the three single-axis cases of Figures 4-6 (dx = 0.5, dy = 0.1, dz = 0.1 m)")  # fmt: skip
    p.add_argument("--out", type=Path, default=default_out("zero_input"), metavar="DIR",
                   help="output folder of the --paper files when --csv/--plot are not given")  # fmt: skip
    return p


def _summary(axis: str, res: dict[str, np.ndarray], onset: float) -> str:
    after = res["t"] >= onset
    t_after = res["t"][after]
    parts = []
    for n in ("p", "q", "r"):
        acc = np.abs(np.degrees(res[n + "_dot"][after]))
        first = t_after[np.argmax(acc > 0.01)] if (acc > 0.01).any() else float("nan")
        parts.append(
            f"{n}: final {np.degrees(res[n][-1]):+9.3f} deg/s, |acc|>0.01 at {first:.2f} s"
        )
    return f"[{axis}] " + "; ".join(parts)


def main(argv: Sequence[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.zero_input", _main, argv)


def _main(argv: Sequence[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    common: dict[str, Any] = dict(
        profile=a.profile, onset=a.onset, duration=a.duration, ramp_time=a.ramp_time,
        frequency=a.frequency, kappa=a.kappa, substeps=a.substeps,
    )  # fmt: skip
    if a.paper:
        jobs = []
        for axis, vec in PAPER_CASES.items():
            stem = f"zero_input_d{axis}"
            csv_path = (
                a.csv.with_name(f"{a.csv.stem}_d{axis}{a.csv.suffix}")
                if a.csv
                else a.out / f"{stem}.csv"
            )
            png = (
                a.plot.with_name(f"{a.plot.stem}_d{axis}{a.plot.suffix}")
                if a.plot
                else a.out / f"{stem}.png"
            )
            title = (
                f"Zero-input response, {a.profile} shift Δ{axis} = {max(vec, key=abs)} m "
                f"at t0 = {a.onset} s"
            )
            jobs.append((axis, vec, csv_path, png, title))
    else:
        title = f"Zero-input response, {a.profile} shift {a.shift} m"
        jobs = [("custom", a.shift, a.csv, a.plot, title)]
    for _, _, csv_path, png, _ in jobs:  # check every path before computing anything
        if csv_path is not None:
            writable_file(csv_path, "--csv")
        if png is not None:
            writable_file(png, "--plot")
    lines = []
    with Outputs() as out:  # files appear only if everything succeeded
        for axis, vec, csv_path, png, title in jobs:
            res = zero_input_response(shift=vec, **common)
            if not all(np.isfinite(v).all() for v in res.values()):
                raise UsageError("the response is not finite; check --kappa and the shift")
            if csv_path is not None:
                write_csv(res, out.path(csv_path, "--csv"))
            if png is not None:
                plot(res, out.path(png, "--plot"), a.onset, title)
            lines.append(_summary(axis, res, a.onset))
            written = [str(p) for p in (csv_path, png) if p is not None]
            if written:
                lines.append(f"  wrote {' and '.join(written)}")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
