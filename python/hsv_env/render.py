"""Rendering of an HSVCentroid-v0 episode with matplotlib (used by ``render_mode`` of the env).

[`render_history`][hsv_env.render.render_history] draws the ``info`` dicts of an episode (the one of ``reset`` followed by
one per step, see the env's ``info``) in three rows against time t [s]:

1. body rates p, q, r (solid) and their references (dashed) [°/s];
2. surface deflections δR, δL, δr [°];
3. the true centre-of-mass shift Δx, Δy, Δz [m].

Without ``show`` the figure is drawn off-screen on an Agg canvas (no pyplot, no display needed)
and an RGB ``uint8`` array of shape (H, W, 3) is returned (``render_mode="rgb_array"``). With
``show=True`` (``render_mode="human"``) the figure is a pyplot figure in interactive mode, updated
in place on every call, and returned so that the caller can pass it back; on a non-interactive
backend (e.g. ``MPLBACKEND=Agg``) showing is a no-op.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import Any

import numpy as np

#: Figure size (inches) and resolution: 640 × 560 pixels.
FIGSIZE: tuple[float, float] = (6.4, 5.6)
DPI: int = 100

_RAD2DEG = 180.0 / np.pi
_COLORS = ("tab:blue", "tab:orange", "tab:green")
_ROWS: tuple[tuple[str, tuple[str, str, str], str], ...] = (
    ("rate", ("p", "q", "r"), "rate [°/s]"),
    ("deflection", ("δR", "δL", "δr"), "deflection [°]"),
    ("shift", ("Δx", "Δy", "Δz"), "shift [m]"),
)


def _series(history: Sequence[dict[str, Any]]) -> dict[str, np.ndarray]:
    n = len(history)
    out = {
        "t": np.fromiter((float(h["t"]) for h in history), dtype=np.float64, count=n),
    }
    for key, scale in (
        ("rate", _RAD2DEG),
        ("rate_ref", _RAD2DEG),
        ("deflection", _RAD2DEG),
        ("shift", 1.0),
    ):
        if n == 0:
            out[key] = np.zeros((0, 3))
        else:
            out[key] = np.asarray([h[key] for h in history], dtype=np.float64).reshape(n, 3) * scale
    return out


def _interactive_backend() -> bool:
    import matplotlib

    backend = str(matplotlib.get_backend()).lower()
    try:
        from matplotlib.backends import BackendFilter, backend_registry

        non_interactive = backend_registry.list_builtin(BackendFilter.NON_INTERACTIVE)
    except ImportError:  # matplotlib < 3.9
        from matplotlib import rcsetup

        # the list left matplotlib's type hints when the registry replaced it
        non_interactive = list(vars(rcsetup)["non_interactive_bk"])
    return backend not in [b.lower() for b in non_interactive]


def _build(figure: Any) -> dict[str, Any]:
    """Creates the axes and line artists on ``figure`` and returns them."""
    figure.clear()
    axes = figure.subplots(3, 1, sharex=True)
    lines: dict[str, list[Any]] = {}
    for ax, (key, names, ylabel) in zip(axes, _ROWS, strict=True):
        lines[key] = [
            ax.plot([], [], color=c, lw=1.2, label=name)[0]
            for c, name in zip(_COLORS, names, strict=True)
        ]
        if key == "rate":
            lines["rate_ref"] = [
                ax.plot([], [], color=c, lw=1.0, ls="--", label=f"{name}_ref")[0]
                for c, name in zip(_COLORS, names, strict=True)
            ]
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=7, ncol=6 if key == "rate" else 3)
    axes[-1].set_xlabel("t [s]")
    title = figure.suptitle("HSVCentroid-v0", fontsize=10)
    # Fixed margins: tight_layout would cost a full extra draw on every new figure.
    figure.subplots_adjust(left=0.12, right=0.97, bottom=0.09, top=0.93, hspace=0.12)
    state = {"axes": axes, "lines": lines, "title": title}
    figure._hsv_render_state = state
    return state


def _update(state: dict[str, Any], data: dict[str, np.ndarray]) -> None:
    t = data["t"]
    for key, artists in state["lines"].items():
        for j, line in enumerate(artists):
            line.set_data(t, data[key][:, j])
    t_end = float(t[-1]) if t.size else 0.0
    for ax in state["axes"]:
        ax.relim()
        ax.autoscale_view(scalex=False, scaley=True)
        ax.set_xlim(0.0, max(t_end, 0.1))
    state["title"].set_text(f"HSVCentroid-v0   t = {t_end:.2f} s   ({max(t.size - 1, 0)} steps)")


_LOCAL = threading.local()


def _offscreen_figure() -> Any:
    """One reusable off-screen Agg figure per thread (the pixels returned are a copy)."""
    figure = getattr(_LOCAL, "figure", None)
    if figure is None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        figure = Figure(figsize=FIGSIZE, dpi=DPI)
        FigureCanvasAgg(figure)
        _LOCAL.figure = figure
    return figure


def _rgb(figure: Any) -> np.ndarray:
    figure.canvas.draw()
    return np.array(np.asarray(figure.canvas.buffer_rgba())[..., :3], dtype=np.uint8)


def render_history(
    history: Sequence[dict[str, Any]], figure: Any = None, show: bool = False
) -> np.ndarray | Any:
    """Draws an episode's ``info`` history.

    Args:
        history: the info dicts of the episode (from ``reset``, then one per step); each needs
            ``t``, ``rate``, ``rate_ref``, ``deflection`` [rad] and ``shift`` [m].
        figure: a figure returned by an earlier call (or any matplotlib figure) to draw on;
            ``None``: without ``show``, a reusable off-screen Agg figure (one per thread, not
            pyplot-managed); with ``show``, a new pyplot figure (also replacing a figure whose
            window was closed or that pyplot does not manage).
        show: display the figure (pyplot interactive mode) instead of returning pixels.

    Returns:
        ``show=False``: the RGB image as a ``uint8`` array of shape (H, W, 3).
        ``show=True``: the figure (pass it back to update it in place).
    """
    data = _series(history)
    if figure is not None and show:
        import matplotlib.pyplot as plt

        if not plt.fignum_exists(getattr(figure, "number", -1)):  # the window was closed
            figure = None
    if figure is None:
        if show:
            import matplotlib.pyplot as plt

            plt.ion()
            figure = plt.figure(figsize=FIGSIZE, dpi=DPI)
        else:
            figure = _offscreen_figure()
    state = getattr(figure, "_hsv_render_state", None)
    if state is None or any(ax not in figure.axes for ax in state["axes"]):
        state = _build(figure)
    _update(state, data)
    if not show:
        return _rgb(figure)
    import matplotlib.pyplot as plt

    figure.canvas.draw_idle()
    if _interactive_backend() and plt.fignum_exists(getattr(figure, "number", -1)):
        plt.show(block=False)
        figure.canvas.flush_events()
        plt.pause(1e-3)
    else:
        figure.canvas.draw()
    return figure


__all__ = ["render_history", "FIGSIZE", "DPI"]
