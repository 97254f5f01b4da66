"""The zero-input response to a centroid shift (the paper's Figures 4–6).

The surfaces are held at the trim of the *unshifted* vehicle at t = 0 (docs/model.md §7), the vehicle
starts at the default initial condition, the shift r(t) follows the chosen profile from the onset
on, and the run is open loop with no envelope stop (the rates leave the §8 envelope).

[`zero_input_response`][hsv_env.open_loop.zero_input_response] runs it, [`write_csv`][hsv_env.open_loop.write_csv] and [`plot`][hsv_env.open_loop.plot] write it; the command is
``python -m hsv_env.zero_input``. The CSV has a header and one row per control step from t = 0 to
t = T inclusive, with the columns ``t,p,q,r,p_dot,q_dot,r_dot,alpha,beta,mu,gamma,chi,V,h,dR,dL,dr``
in SI units (s, rad/s, rad/s², rad, m/s, m, rad).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ._core import CONTROL_PERIOD_S
from .errors import InvalidInputError
from .simulator import Simulator

COLUMNS: tuple[str, ...] = (
    "t", "p", "q", "r", "p_dot", "q_dot", "r_dot", "alpha", "beta", "mu", "gamma", "chi",
    "V", "h", "dR", "dL", "dr",
)  # fmt: skip
PROFILES = ("step", "ramp", "sine")
#: The three single-axis cases of the paper's Figures 4–6 [m].
PAPER_CASES: dict[str, tuple[float, float, float]] = {
    "x": (0.5, 0.0, 0.0),
    "y": (0.0, 0.1, 0.0),
    "z": (0.0, 0.0, 0.1),
}


class ZeroInputResult(dict):
    """One array per CSV column (SI units), plus where the run first left the envelope.

    ``envelope_exit`` is ``(t, reason)`` for the first sample outside the docs/model.md §8
    envelope (reason as in ``info["termination_reason"]``), or ``None`` if the run stayed inside.
    The experiment runs open loop and does not stop there.
    """

    envelope_exit: tuple[float, str] | None = None


def zero_input_response(
    shift: Sequence[float] = (0.5, 0.0, 0.0),
    profile: str = "step",
    onset: float = 1.0,
    duration: float = 5.0,
    ramp_time: float = 1.0,
    frequency: float = 0.5,
    kappa: float = 0.05,
    substeps: int = 2,
) -> ZeroInputResult:
    """Runs the zero-input experiment and returns one array per CSV column (SI units).

    ``shift`` is r̄ = [Δx, Δy, Δz] in m, ``onset`` t0 and ``duration`` T in s, ``ramp_time`` in s
    (ramp profile), ``frequency`` in Hz (sine profile).
    """
    if profile not in PROFILES:
        raise InvalidInputError(f"profile: {profile!r} is not one of {', '.join(PROFILES)}")
    if (
        isinstance(duration, bool)
        or not isinstance(duration, (int, float))
        or not (math.isfinite(duration) and 0 < duration <= 600)
    ):
        raise InvalidInputError(f"duration: must be in (0, 600] s, got {duration}")
    n_steps = round(duration / CONTROL_PERIOD_S)
    if abs(n_steps * CONTROL_PERIOD_S - duration) > 1e-9:
        raise InvalidInputError(f"duration: must be a multiple of {CONTROL_PERIOD_S} s")
    sim = Simulator(
        shift_profile=profile,
        shift_vector=shift,
        shift_onset=onset,
        shift_ramp_time=ramp_time,
        shift_frequency=frequency,
        kappa=kappa,
        substeps=substeps,
    )
    hold = sim.command  # the trim of the unshifted vehicle, held open loop
    rows = np.empty((n_steps + 1, len(COLUMNS)))
    exit_at: tuple[float, str] | None = None
    for k in range(n_steps + 1):
        if k > 0:
            sim.step(hold)
        s = sim.state
        if exit_at is None and s["envelope_violation"] is not None:
            exit_at = (k * CONTROL_PERIOD_S, str(s["envelope_violation"]))
        rows[k] = (
            k * CONTROL_PERIOD_S, s["p"], s["q"], s["r"], s["p_dot"], s["q_dot"], s["r_dot"],
            s["alpha"], s["beta"], s["mu"], s["gamma"], s["chi"], s["V"], s["h"],
            s["delta_R"], s["delta_L"], s["delta_r"],
        )  # fmt: skip
    out = ZeroInputResult({c: rows[:, i].copy() for i, c in enumerate(COLUMNS)})
    out.envelope_exit = exit_at
    return out


def write_csv(result: dict[str, np.ndarray], path: str | Path) -> None:
    """Writes the result with the header ``t,p,q,...,dr``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        n = len(result["t"])
        for k in range(n):
            w.writerow([repr(float(result[c][k])) for c in COLUMNS])


def plot(
    result: dict[str, np.ndarray], path: str | Path, onset: float, title: str, zoom: float = 1.0
) -> None:
    """Rates, angular accelerations and α, β, μ against time, with the onset marked.

    The right column zooms on the first ``zoom`` seconds after the onset (what reacts first),
    and a red line marks where the run first leaves the envelope (``result.envelope_exit``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result["t"]
    exit_at = getattr(result, "envelope_exit", None)
    fig, axes = plt.subplots(
        3, 2, figsize=(13, 9), sharex="col", gridspec_kw={"width_ratios": [3, 2]}
    )
    groups = [
        (("p", "q", "r"), "body rate (deg/s)"),
        (("p_dot", "q_dot", "r_dot"), "angular acceleration (deg/s²)"),
        (("alpha", "beta", "mu"), "angle (deg)"),
    ]
    window = (t >= onset - 0.05 * zoom) & (t <= onset + zoom)
    for row, (names, label) in enumerate(groups):
        full, near = axes[row]
        for n in names:
            full.plot(t, np.degrees(result[n]), label=n)
            near.plot(t[window], np.degrees(result[n][window]), label=n)
        for ax in (full, near):
            ax.axvline(onset, color="k", ls="--", lw=0.8, label="onset")
            ax.grid(alpha=0.3)
        if exit_at is not None:
            full.axvline(
                exit_at[0], color="C3", lw=1.2, label=f"leaves the envelope ({exit_at[1]})"
            )
            if exit_at[0] <= onset + zoom:
                near.axvline(exit_at[0], color="C3", lw=1.2)
        full.set_ylabel(label)
        full.legend(loc="upper left", fontsize=8)
    axes[0, 1].set_title(f"first {zoom:g} s after the onset", fontsize=10)
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    if exit_at is not None:
        axes[0, 0].annotate(
            f"envelope left at t = {exit_at[0]:.2f} s\n({exit_at[1]}, docs/model.md §8)",
            xy=(exit_at[0], 0.97), xycoords=("data", "axes fraction"), xytext=(4, 0), va="top",
            textcoords="offset points", fontsize=8, color="C3",
        )  # fmt: skip
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
