"""Figures of the benchmark tools: rate tracking with error panels, and box plots with success %.

Used by ``python -m hsv_env.bench`` (``tracking.png``, ``rms_boxplot.png``), ``python -m
hsv_env.compare`` and ``python -m hsv_env.scenario``. Every function takes episode results of
[`hsv_env.evaluation`][hsv_env.evaluation] (recorded with ``record=True`` for the tracking figure) and writes a PNG.
Time histories are in SI units (rad/s, rad, m); the figures show degrees.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from ..entries import LABELS, NAMES
from ..envs import HSVCentroidEnv

#: Curves that may diverge and are therefore left out of the axis limits.
UNBOUNDED = ("trim_hold",)

#: Line styles that, with the ten colours of the tab10 cycle, tell up to 40 entries apart.
LINE_STYLES: tuple[Any, ...] = ("-", "--", "-.", ":")


def entry_styles(names: Sequence[str]) -> dict[str, dict[str, Any]]:
    """A distinct ``color`` and ``ls`` (line style) per entry: an entry of the registry
    (`hsv_env.entries.NAMES`) keeps the same style in every figure, the others (one's own
    policies) follow; colour ``k mod 10`` of tab10 and line style ``k div 10``, so that the
    eleventh entry is not a second solid blue."""
    order = [*NAMES, *[n for n in names if n not in NAMES]]
    out = {}
    for n in names:
        k = order.index(n)
        out[n] = {"color": f"C{k % 10}", "ls": LINE_STYLES[(k // 10) % len(LINE_STYLES)]}
    return out


#: The physical surfaces of a trajectory's ``deflection`` [δR, δL, δr], as the faults name them.
SURFACE_LABELS: tuple[tuple[str, str], ...] = (
    ("right_elevon", "δR (right elevon)"),
    ("left_elevon", "δL (left elevon)"),
    ("rudder", "δr (rudder)"),
)


def fault_of(options: Mapping[str, Any]) -> dict[str, Any] | None:
    """A scenario's actuator fault (its ``fault`` option with the onset and surface resolved),
    or None without one."""
    f = options.get("fault") or {}
    if f.get("kind", "none") == "none":
        return None
    return {**f, "surface": f.get("surface", "right_elevon"), "onset": float(f.get("onset", 0.0))}


def describe_fault(options: Mapping[str, Any]) -> str:
    """``"stuck left_elevon (+5°) from t_f = 2 s, delay 3 steps (30 ms)"``: the fault and the
    delay of a scenario, for a title; ``""`` with neither."""
    parts = []
    f = fault_of(options)
    if f is not None:
        detail = {
            "effectiveness": f"λ = {f.get('effectiveness', 1.0):.3g}",
            "stuck": f"offset {f.get('offset', 0.0):+.3g}°",
            "rate_limit": f"ρ = {f.get('rate_factor', 1.0):.3g}",
        }.get(str(f["kind"]), "")
        parts.append(f"{f['kind']} {f['surface']} ({detail}) from t_f = {f['onset']:.3g} s")
    d = int(options.get("delay", 0) or 0)
    if d:
        parts.append(f"delay {d} steps ({10 * d} ms)")
    return ", ".join(parts)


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
    fault: Mapping[str, Any] | None = None,
) -> None:
    """Writes [`build_tracking_figure`][hsv_env.analysis.figures.build_tracking_figure] to ``path`` (PNG, PDF or SVG by the suffix)."""
    fig = build_tracking_figure(histories, title, onset, fault)
    fig.savefig(path, dpi=110)
    _plt().close(fig)


def _tracking_rate_rows(axes: Any, histories: Mapping[str, Any], names: list[str],
                        bounded: list[str], first: Any, styles: Mapping[str, Any]) -> None:  # fmt: skip
    """The rows of p, q, r: rate and reference, error, command (deg/s, deg/s, deg)."""
    colors = {n: styles[n]["color"] for n in names}
    lstyle = {n: styles[n]["ls"] for n in names}
    for i, axis in enumerate("pqr"):
        ref = np.degrees(first["rate_ref"][:, i])
        ax_r, ax_e, ax_u = axes[i]
        ax_r.plot(first["t"], ref, "k--", lw=1.5, label="reference")
        for n in names:
            tr = histories[n].trajectory
            label = LABELS.get(n, n)
            rate = np.degrees(tr["rate"][:, i])
            err = np.degrees(tr["rate"][:, i] - tr["rate_ref"][:, i])
            ax_r.plot(tr["t"], rate, lw=1, color=colors[n], ls=lstyle[n], label=label)
            ax_e.plot(tr["t"], err, lw=1, color=colors[n], ls=lstyle[n], label=label)
            ax_u.plot(tr["t"], tr["action"][:, i] * 20.0, lw=1, color=colors[n], ls=lstyle[n],
                      label=label)  # fmt: skip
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


def _tracking_surface_row(surf_axes: Any, histories: Mapping[str, Any], names: list[str],
                          bounded: list[str], styles: Mapping[str, Any],
                          fault: Mapping[str, Any] | None) -> None:  # fmt: skip
    """The row of the true surface positions δR, δL, δr (deg; the faulty one titled)."""
    colors = {n: styles[n]["color"] for n in names}
    lstyle = {n: styles[n]["ls"] for n in names}
    for j, (surface, name) in enumerate(SURFACE_LABELS):
        ax = surf_axes[j]
        for n in names:
            tr = histories[n].trajectory
            if "deflection" in tr:
                ax.plot(tr["t"], np.degrees(tr["deflection"][:, j]), lw=1, color=colors[n],
                        ls=lstyle[n], label=LABELS.get(n, n))  # fmt: skip
        ax.set_ylim(*axis_limits([np.degrees(histories[n].trajectory["deflection"][:, j])
                                  for n in bounded if "deflection" in histories[n].trajectory]))  # fmt: skip
        ax.set_ylabel(f"{name.split()[0]} true position (deg)")
        if fault is not None and fault.get("surface") == surface:
            ax.set_title(f"{name}: {fault['kind']} from t_f = {float(fault['onset']):.3g} s",
                         fontsize=9, color="tab:red")  # fmt: skip
        else:
            ax.set_title(name, fontsize=9)


def _tracking_bottom_row(row: Any, histories: Mapping[str, Any], names: list[str],
                         bounded: list[str], first: Any, styles: Mapping[str, Any],
                         onset: float | None) -> Any:  # fmt: skip
    """The bottom row: the shift r(t), |e| on a log scale, each entry's RMS error as text;
    returns the text's (blank) axes."""
    colors = {n: styles[n]["color"] for n in names}
    lstyle = {n: styles[n]["ls"] for n in names}
    ax_s, ax_m, ax_blank = row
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
                      color=colors[n], ls=lstyle[n], label=LABELS.get(n, n))  # fmt: skip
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
    return ax_blank


def _mark_onsets(axes_all: Any, axes: Any, ax_blank: Any, onset: float | None,
                 fault: Mapping[str, Any] | None) -> None:  # fmt: skip
    """The shift onset t0 (dotted) and the fault onset t_f (dash-dotted, red) in every panel."""
    t_f = None if fault is None else float(fault["onset"])
    for ax in axes_all.ravel():
        if ax is ax_blank:
            continue
        ax.grid(alpha=0.3)
        if onset is not None:
            ax.axvline(onset, color="k", ls=":", lw=1)
        if t_f is not None:
            ax.axvline(t_f, color="tab:red", ls="-.", lw=1)
    if onset is not None:
        axes[0, 0].annotate(
            f"shift onset t0 = {onset:.2f} s", xy=(onset, 1.0), xycoords=("data", "axes fraction"),
            xytext=(3, -10), textcoords="offset points", fontsize=8,
        )  # fmt: skip
    if t_f is not None:
        axes[0, 1].annotate(
            f"fault onset t_f = {t_f:.2f} s", xy=(t_f, 1.0), xycoords=("data", "axes fraction"),
            xytext=(3, -10), textcoords="offset points", fontsize=8, color="tab:red",
        )  # fmt: skip


def build_tracking_figure(
    histories: Mapping[str, Any],
    title: str,
    onset: float | None = None,
    fault: Mapping[str, Any] | None = None,
) -> Any:
    """p, q, r against their references, the rate errors, the commands, the true surface
    positions and the shift.

    ``histories`` maps a controller name to an [`EpisodeResult`][hsv_env.evaluation.EpisodeResult] with a
    trajectory, all of the same scenario. Columns: rate and reference (deg/s), error ω − ω_ref
    (deg/s), command (deg); a fourth row shows the true positions of the three surfaces δR, δL,
    δr (deg; the faulty one's panel titled with its fault), a bottom row the shift r(t) (m) and
    each controller's RMS error. The shift onset t0 is marked in every panel (dotted), the fault
    onset t_f of ``fault`` (the scenario's ``fault`` option, [`fault_of`][hsv_env.analysis.figures.fault_of]) too (dash-dotted,
    red). Curves of `UNBOUNDED` controllers (the trim hold, which diverges) are drawn but
    do not set the axis limits, unless nothing else is plotted.
    """
    plt = _plt()
    names = list(histories)
    bounded = [n for n in names if n not in UNBOUNDED] or names
    # the reference and the shift from the longest flight (the others may end early)
    first = max((histories[n].trajectory for n in names), key=lambda tr: len(tr["t"]))
    fig, axes_all = plt.subplots(
        5, 3, figsize=(15, 12.5), sharex=True, gridspec_kw={"height_ratios": [1, 1, 1, 0.9, 0.8]}
    )
    styles = entry_styles(names)
    surf_axes = axes_all[3]
    axes = np.vstack([axes_all[:3], axes_all[4:]])
    _tracking_rate_rows(axes, histories, names, bounded, first, styles)
    _tracking_surface_row(surf_axes, histories, names, bounded, styles, fault)
    ax_blank = _tracking_bottom_row(axes[3], histories, names, bounded, first, styles, onset)
    _mark_onsets(axes_all, axes, ax_blank, onset, fault)
    # one legend above the panels (as many entries as a bench has, none over a curve)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    top = 0.995 - 0.02 * (title.count("\n") + 1)  # below the title's lines
    fig.legend(handles, labels, loc="upper center", ncol=min(len(labels), 7), fontsize=8,
               bbox_to_anchor=(0.5, top), frameon=False)  # fmt: skip
    for ax in axes[3, :2]:
        ax.set_xlabel("t (s)")
    ax_blank.set_xlabel("")
    surf_axes[2].set_xlabel("t (s)")
    surf_axes[2].xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(title, y=0.995, va="top")
    rows = -(-len(labels) // 7)
    fig.tight_layout(rect=(0, 0, 1, top - 0.016 * rows - 0.005))
    return fig


def boxplot(
    results: Mapping[str, Sequence[Any]],
    path: str | Path,
    severities: Sequence[str],
    group: str = "severity",
) -> None:
    """Writes [`build_boxplot`][hsv_env.analysis.figures.build_boxplot] to ``path``."""
    fig = build_boxplot(results, severities, group)
    fig.savefig(path, dpi=110)
    _plt().close(fig)


def build_boxplot(
    results: Mapping[str, Sequence[Any]], severities: Sequence[str], group: str = "severity"
) -> Any:
    """RMS rate error (deg/s, log scale) per group and controller, with each box's success %.

    ``results`` maps a controller name to its episode results; failed episodes are included in the
    box with the metrics of the steps they flew, and counted in the success % written above it.
    ``group``: the result attribute of the panels (``severity``; ``fault_kind`` on the faults
    suite), in the order of ``severities``. The entries' names stand below the boxes, rotated
    and right-aligned so that long names do not overlap.
    """
    plt = _plt()
    sevs = [
        s for s in severities if any(getattr(r, group) == s for rs in results.values() for r in rs)
    ]
    width = max(4.0, 0.42 * len(results) + 1.2)
    cols = 2 if len(sevs) > 2 else len(sevs)  # two panels a row: wide enough for every label
    rows = -(-len(sevs) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, 5.6 * rows), squeeze=False)
    for ax in axes.ravel()[len(sevs) :]:
        ax.axis("off")
    for ax, sev in zip(axes.ravel(), sevs, strict=False):
        data, success = [], []
        for rs in results.values():
            eps = [r for r in rs if getattr(r, group) == sev]
            data.append([r.metrics["rms"] for r in eps])
            success.append(100.0 * sum(r.success for r in eps) / max(len(eps), 1))
        ax.boxplot(data, tick_labels=[LABELS.get(c, c) for c in results], showfliers=True)
        ax.set_yscale("log")
        ax.set_title(f"{sev} ({len(data[0])} episodes)", pad=16)
        ax.set_ylabel("RMS rate error (deg/s)")
        plt.setp(ax.get_xticklabels(), rotation=40, ha="right", rotation_mode="anchor", fontsize=7)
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
    group: str = "severity",
    unit: str = "°/s",
) -> None:
    """Per severity (per ``group``, a result attribute: ``fault_kind`` on the faults suite),
    the fraction of episodes with ``metric`` (in ``unit``) ≤ τ against τ (log axis), one curve
    per entry in a style of its own ([`entry_styles`][hsv_env.analysis.figures.entry_styles]; the
    performance profile of Agarwal et al., NeurIPS 2021)."""
    plt = _plt()
    labels = labels or LABELS
    styles = entry_styles(list(results))
    sevs = [
        s for s in severities if any(getattr(r, group) == s for rs in results.values() for r in rs)
    ]
    fig, axes = plt.subplots(
        1, len(sevs), figsize=(3.6 * len(sevs), 3.4), sharey=True, squeeze=False
    )
    for ax, sev in zip(axes[0], sevs, strict=True):
        vals = {
            n: np.sort([r.metrics[metric] for r in rs if getattr(r, group) == sev])
            for n, rs in results.items()
        }
        finite = np.concatenate([v[np.isfinite(v) & (v > 0)] for v in vals.values()])
        lo, hi = np.percentile(finite, 0.5) * 0.8, np.percentile(finite, 99.5) * 1.25
        tau = np.geomspace(lo, hi, 300)
        for n, v in vals.items():
            frac = np.searchsorted(v, tau, side="right") / max(len(v), 1)
            ax.plot(tau, frac, label=labels.get(n, n), lw=1.4, **styles[n])
        ax.set_xscale("log")
        ax.set_xlabel(f"τ ({metric}, {unit})")
        ax.set_title(sev)
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("fraction of episodes ≤ τ")
    # beside the panels, never over a curve
    axes[0][-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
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
    group: str = "severity",
    unit: str = "°/s",
) -> None:
    """Per severity (per ``group``, a row key: ``fault`` for the faults suite's rows), each
    entry's paired difference to the reference (mean and 95 % interval, in ``unit``; rows of
    [`hsv_env.analysis.statistics.paired_table`][hsv_env.analysis.statistics.paired_table]), the oracle's marked as the floor."""
    plt = _plt()
    sevs = [s for s in severities if any(r[group] == s for r in rows)]
    fig, axes = plt.subplots(
        1, len(sevs), figsize=(3.6 * len(sevs), 3.6), sharey=True, squeeze=False
    )
    for ax, sev in zip(axes[0], sevs, strict=True):
        rs = [r for r in rows if r[group] == sev and not r.get("reference")]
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
        ref = next((r for r in rows if r[group] == sev and r.get("reference")), None)
        ax.set_xscale("symlog", linthresh=0.005)
        # decades only, and none inside the linear band: the labels near zero never collide
        lo_x, hi_x = ax.get_xlim()
        ticks = [0.0] + [s * 10.0**k for k in range(-2, 3) for s in (-1.0, 1.0)
                         if lo_x <= s * 10.0**k <= hi_x]  # fmt: skip
        ax.set_xticks(sorted(ticks), [f"{t:+g}" if t else "0" for t in sorted(ticks)], fontsize=7)
        ax.set_xlabel(f"paired Δ {rows[0]['metric']} vs {ref.get('label', ref['entry']) if ref else 'reference'} ({unit})",
                      fontsize=8)  # fmt: skip
        ax.set_title(sev)
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    _footer(fig, note)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def corridor_points(suite: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """The initial altitude (m), Mach number and severity of every episode of ``suite`` (as the
    env resolves them at reset: ``info["altitude"]``, ``info["mach"]``)."""
    env = HSVCentroidEnv()
    h, m, sev = [], [], []
    for ep in suite["episodes"]:
        _, info = env.reset(options=ep["options"])
        h.append(float(info["altitude"]))
        m.append(float(info["mach"]))
        sev.append(str(ep["severity"]))
    return {"altitude": np.array(h), "mach": np.array(m), "severity": np.array(sev)}


def corridor_figure(suites: Mapping[str, Mapping[str, Any]], path: str | Path,
                    note: str | None = None) -> None:  # fmt: skip
    """The flight-condition corridor: initial altitude (km) against Mach of every episode of
    each suite (one marker per suite, one colour per shift severity), over the box of the
    ``realistic`` condition set (``_core.CONDITION_SETS``: altitude and Mach ranges) and the
    paper's point (``ideal``)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    real, ideal = _core.CONDITION_SETS["realistic"], _core.CONDITION_SETS["ideal"]
    (h0, h1), (m0, m1) = real["altitude"], real["mach"]
    ax.add_patch(plt.Rectangle((m0, h0 / 1e3), m1 - m0, (h1 - h0) / 1e3, fill=False, ls="--",
                               color="0.3", label="realistic corridor"))  # fmt: skip
    markers = ("o", "x", "^", "s")
    sev_color = {s: f"C{i}" for i, s in enumerate(("nominal", "mild", "moderate", "severe"))}
    for (name, suite), marker in zip(suites.items(), markers, strict=False):
        pts = corridor_points(suite)
        for sev, color in sev_color.items():
            k = pts["severity"] == sev
            if k.any():
                ax.scatter(pts["mach"][k], pts["altitude"][k] / 1e3, s=9, marker=marker,
                           color=color, alpha=0.6, label=f"{name}: {sev} ({int(k.sum())})")  # fmt: skip
    point = corridor_points(
        {"episodes": [{"severity": "nominal", "options": {"conditions": "ideal"}}]}
    )
    ax.plot(point["mach"], point["altitude"] / 1e3, "k*", ms=14, label="ideal: the paper's point")
    ax.set_xlabel("initial Mach number")
    ax.set_ylabel("initial altitude h0 (km)")
    ax.set_title("Flight conditions of the suites' episodes")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    del ideal
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    _footer(fig, note)
    fig.savefig(path, dpi=110)
    plt.close(fig)
