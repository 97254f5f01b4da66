"""Figures of the benchmark tools: rate tracking with error panels, and box plots with success %.

Used by ``python -m hsv_env.bench`` (``tracking.png``, ``rms_boxplot.png``), ``python -m
hsv_env.compare`` and ``python -m hsv_env.scenario``. Every function takes episode results of
:mod:`hsv_env.evaluation` (recorded with ``record=True`` for the tracking figure) and writes a PNG.
Time histories are in SI units (rad/s, rad, m); the figures show degrees.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .entries import LABELS

#: Curves that may diverge and are therefore left out of the axis limits.
UNBOUNDED = ("trim_hold",)


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def axis_limits(series: Sequence[np.ndarray], margin: float = 0.1) -> tuple[float, float]:
    """Limits that hold every finite value of ``series``, widened by ``margin`` of the span."""
    vals = np.concatenate([np.ravel(s)[np.isfinite(np.ravel(s))] for s in series] or [np.zeros(1)])
    if vals.size == 0:
        return -1.0, 1.0
    lo, hi = float(vals.min()), float(vals.max())
    span = hi - lo
    pad = margin * span if span > 0 else max(abs(hi), 1e-3) * margin + 1e-6
    return lo - pad, hi + pad


def onset_of(options: Mapping[str, Any]) -> float | None:
    """The shift onset t0 of a scenario's options (s), or None without a shift."""
    sh = options.get("shift") or {}
    if sh.get("profile", "none") == "none":
        return None
    return float(sh["onset"])


def tracking_figure(
    histories: Mapping[str, Any],
    path: str | Path,
    title: str,
    onset: float | None = None,
) -> None:
    """Writes :func:`build_tracking_figure` to ``path`` (PNG, PDF or SVG by the suffix)."""
    fig = build_tracking_figure(histories, title, onset)
    fig.savefig(path, dpi=110)
    _plt().close(fig)


def build_tracking_figure(
    histories: Mapping[str, Any], title: str, onset: float | None = None
) -> Any:
    """p, q, r against their references, the rate errors, the commands and the shift.

    ``histories`` maps a controller name to an :class:`~hsv_env.evaluation.EpisodeResult` with a
    trajectory, all of the same scenario. Columns: rate and reference (deg/s), error ω − ω_ref
    (deg/s), command (deg); a bottom row shows the shift r(t) (m) and each controller's RMS error.
    The onset t0 is marked in every panel. Curves of :data:`UNBOUNDED` controllers (the trim hold,
    which diverges) are drawn but do not set the axis limits, unless nothing else is plotted.
    """
    plt = _plt()
    names = list(histories)
    bounded = [n for n in names if n not in UNBOUNDED] or names
    first = histories[names[0]].trajectory
    fig, axes = plt.subplots(
        4, 3, figsize=(15, 10), sharex=True, gridspec_kw={"height_ratios": [1, 1, 1, 0.8]}
    )
    colors = {n: f"C{i}" for i, n in enumerate(names)}
    for i, axis in enumerate("pqr"):
        ref = np.degrees(first["rate_ref"][:, i])
        ax_r, ax_e, ax_u = axes[i]
        ax_r.plot(first["t"], ref, "k--", lw=1.5, label="reference")
        for n in names:
            tr = histories[n].trajectory
            label = LABELS.get(n, n)
            rate = np.degrees(tr["rate"][:, i])
            err = np.degrees(tr["rate"][:, i] - tr["rate_ref"][:, i])
            ax_r.plot(tr["t"], rate, lw=1, color=colors[n], label=label)
            ax_e.plot(tr["t"], err, lw=1, color=colors[n], label=label)
            ax_u.plot(tr["t"], tr["action"][:, i] * 20.0, lw=1, color=colors[n], label=label)
        rates = [np.degrees(histories[n].trajectory["rate"][:, i]) for n in bounded]
        errs = [
            np.degrees(
                histories[n].trajectory["rate"][:, i] - histories[n].trajectory["rate_ref"][:, i]
            )
            for n in bounded
        ]
        ax_r.set_ylim(*axis_limits([ref, *rates]))
        ax_e.set_ylim(*axis_limits(errs))
        ax_u.set_ylim(
            *axis_limits([histories[n].trajectory["action"][:, i] * 20.0 for n in bounded])
        )
        ax_r.set_ylabel(f"{axis} (deg/s)")
        ax_e.set_ylabel(f"e_{axis} = {axis} − {axis}_ref (deg/s)")
        ax_u.set_ylabel(f"δ{'aer'[i]} command (deg)")
    ax_s, ax_m, ax_blank = axes[3]
    for j, (comp, ls) in enumerate(zip(("Δx", "Δy", "Δz"), ("-", "--", ":"), strict=True)):
        ax_s.plot(first["t"], first["shift"][:, j], lw=1.4, ls=ls, label=comp)
    ax_s.set_ylabel("shift r(t) (m)")
    ax_s.legend(fontsize=7, loc="upper left")
    norms = {
        n: np.degrees(np.linalg.norm(h.trajectory["rate"] - h.trajectory["rate_ref"], axis=1))
        for n, h in histories.items()
    }
    for n in names:
        ax_m.semilogy(histories[n].trajectory["t"], np.maximum(norms[n], 1e-5), lw=1,
                      color=colors[n], label=LABELS.get(n, n))  # fmt: skip
    top = max(float(np.nanmax(norms[n])) for n in bounded)
    low = min(float(np.nanpercentile(norms[n], 5)) for n in bounded)
    ax_m.set_ylim(max(low / 2, 1e-5), max(2 * top, 1e-4))
    ax_m.set_ylabel("|e| (deg/s)")
    ax_blank.axis("off")
    with_after = onset is not None and all(
        "rms_after_onset" in h.metrics for h in histories.values()
    )
    lines = ["controller: RMS |e| (deg/s)" + (", after the onset" if with_after else "")]
    for n in names:
        m = histories[n].metrics
        txt = f"{LABELS.get(n, n)}: {m['rms']:.4f}"
        if with_after:
            txt += f", {m['rms_after_onset']:.4f}"
        if not histories[n].success:
            txt += f" (failed: {histories[n].termination_reason})"
        lines.append(txt)
    if any(n in UNBOUNDED for n in names) and len(bounded) < len(names):
        lines.append("trim hold: axes clipped to the controllers' range")
    ax_blank.text(0.0, 1.0, "\n".join(lines), va="top", family="monospace", fontsize=9)
    for ax in axes.ravel():
        if ax is ax_blank:
            continue
        ax.grid(alpha=0.3)
        if onset is not None:
            ax.axvline(onset, color="k", ls=":", lw=1)
    if onset is not None:
        axes[0, 0].annotate(
            f"shift onset t0 = {onset:.2f} s", xy=(onset, 1.0), xycoords=("data", "axes fraction"),
            xytext=(3, -10), textcoords="offset points", fontsize=8,
        )  # fmt: skip
    axes[0, 0].legend(fontsize=7, loc="lower left")
    for ax in axes[3, :2]:
        ax.set_xlabel("t (s)")
    axes[2, 2].set_xlabel("t (s)")
    axes[2, 2].xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def boxplot(
    results: Mapping[str, Sequence[Any]], path: str | Path, severities: Sequence[str]
) -> None:
    """Writes :func:`build_boxplot` to ``path``."""
    fig = build_boxplot(results, severities)
    fig.savefig(path, dpi=110)
    _plt().close(fig)


def build_boxplot(results: Mapping[str, Sequence[Any]], severities: Sequence[str]) -> Any:
    """RMS rate error (deg/s, log scale) per severity and controller, with each box's success %.

    ``results`` maps a controller name to its episode results; failed episodes are included in the
    box with the metrics of the steps they flew, and counted in the success % written above it.
    """
    plt = _plt()
    sevs = [s for s in severities if any(r.severity == s for rs in results.values() for r in rs)]
    fig, axes = plt.subplots(1, len(sevs), figsize=(4 * len(sevs), 4.4), squeeze=False)
    for ax, sev in zip(axes[0], sevs, strict=True):
        data, success = [], []
        for rs in results.values():
            eps = [r for r in rs if r.severity == sev]
            data.append([r.metrics["rms"] for r in eps])
            success.append(100.0 * sum(r.success for r in eps) / max(len(eps), 1))
        ax.boxplot(data, tick_labels=[LABELS.get(c, c) for c in results], showfliers=True)
        ax.set_yscale("log")
        ax.set_title(f"{sev} ({len(data[0])} episodes)", pad=16)
        ax.set_ylabel("RMS rate error (deg/s)")
        ax.tick_params(axis="x", rotation=45)
        ax.grid(alpha=0.3)
        for k, s in enumerate(success, start=1):
            ax.text(
                k, 1.01, f"{s:.0f}%", transform=ax.get_xaxis_transform(), ha="center", va="bottom",
                fontsize=8, color="C3" if s < 100 else "k",
            )  # fmt: skip
    fig.text(
        0.01, 0.01, "numbers above the boxes: success % (episodes flown to the end)", fontsize=8
    )
    fig.tight_layout(rect=(0, 0.03, 1, 0.97))
    return fig


def _footer(fig: Any, note: str | None) -> None:
    if note:
        fig.text(0.005, 0.005, note, fontsize=6, color="0.4", ha="left", va="bottom")


def performance_profile(
    results: Mapping[str, Sequence[Any]],
    path: str | Path,
    severities: Sequence[str],
    title: str,
    metric: str = "rms_after_onset",
    labels: Mapping[str, str] | None = None,
    note: str | None = None,
    unit: str = "°/s",
) -> None:
    """Per severity, the fraction of episodes with ``metric`` (in ``unit``) ≤ τ against τ (log
    axis), one curve per entry (the performance profile of Agarwal et al., NeurIPS 2021)."""
    plt = _plt()
    labels = labels or LABELS
    sevs = [s for s in severities if any(r.severity == s for rs in results.values() for r in rs)]
    fig, axes = plt.subplots(
        1, len(sevs), figsize=(3.6 * len(sevs), 3.4), sharey=True, squeeze=False
    )
    for ax, sev in zip(axes[0], sevs, strict=True):
        vals = {
            n: np.sort([r.metrics[metric] for r in rs if r.severity == sev])
            for n, rs in results.items()
        }
        finite = np.concatenate([v[np.isfinite(v) & (v > 0)] for v in vals.values()])
        lo, hi = np.percentile(finite, 0.5) * 0.8, np.percentile(finite, 99.5) * 1.25
        tau = np.geomspace(lo, hi, 300)
        for n, v in vals.items():
            frac = np.searchsorted(v, tau, side="right") / max(len(v), 1)
            ax.plot(tau, frac, label=labels.get(n, n), lw=1.4, ls="--" if n == "oracle" else "-")
        ax.set_xscale("log")
        ax.set_xlabel(f"τ ({metric}, {unit})")
        ax.set_title(sev)
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("fraction of episodes ≤ τ")
    axes[0][-1].legend(fontsize=7, loc="lower right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    _footer(fig, note)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def paired_difference_plot(
    rows: Sequence[Mapping[str, Any]],
    path: str | Path,
    severities: Sequence[str],
    title: str,
    note: str | None = None,
    unit: str = "°/s",
) -> None:
    """Per severity, each entry's paired difference to the reference (mean and 95 % interval;
    rows of :func:`hsv_env.statistics.paired_table`, in ``unit``), the oracle's marked as the
    floor."""
    plt = _plt()
    sevs = [s for s in severities if any(r["severity"] == s for r in rows)]
    fig, axes = plt.subplots(
        1, len(sevs), figsize=(3.6 * len(sevs), 3.6), sharey=True, squeeze=False
    )
    for ax, sev in zip(axes[0], sevs, strict=True):
        rs = [r for r in rows if r["severity"] == sev and not r.get("reference")]
        y = np.arange(len(rs))
        for i, r in enumerate(rs):
            lo, hi = r["diff_ci"]
            color = (
                "0.5"
                if r.get("floor")
                else {"better": "tab:green", "worse": "tab:red"}.get(r["verdict"], "tab:blue")
            )
            ax.errorbar(
                r["diff"],
                i,
                xerr=[[r["diff"] - lo], [hi - r["diff"]]],
                fmt="o",
                color=color,
                capsize=3,
            )
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_yticks(y, [str(r.get("label", r["entry"])) + (" (floor)" if r.get("floor") else "") for r in rs],
                      fontsize=7)  # fmt: skip
        ref = next((r for r in rows if r["severity"] == sev and r.get("reference")), None)
        ax.set_xscale("symlog", linthresh=0.005)
        ax.set_xlabel(f"paired Δ {rows[0]['metric']} vs {ref.get('label', ref['entry']) if ref else 'reference'} ({unit})",
                      fontsize=8)  # fmt: skip
        ax.set_title(sev)
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    _footer(fig, note)
    fig.savefig(path, dpi=110)
    plt.close(fig)
