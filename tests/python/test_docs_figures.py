"""The figures of the docs pages a reader looks at first: each exists and its page names the
repository command that made it; the corridor command draws what the suites fly."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from hsv_env import _core
from hsv_env import evaluation as ev
from hsv_env.analysis import figures
from hsv_env.cli import corridor

ROOT = Path(__file__).resolve().parents[2]
#: page -> the figures it must show (a figure where a reader would rather look than read)
FIGURES = {
    "env.md": ("corridor.png", "fault_episode.png"),
    "faults.md": ("fault_episode.png", "faults_profile.png"),
    "benchmark.md": ("faults_profile.png",),
    "results.md": ("performance_profile.png", "paired_difference.png", "rms_boxplot.png"),
}
COMMAND = re.compile(r"`(python -m hsv_env\.[a-z_]+[^`]*|make bench)`")


@pytest.mark.parametrize("page", sorted(FIGURES))
def test_each_figure_is_shown_with_the_command_that_made_it(page: str) -> None:
    text = (ROOT / "docs" / page).read_text()
    for name in FIGURES[page]:
        assert (ROOT / "docs" / name).is_file(), name
        m = re.search(rf"!\[[^\]]*\]\({re.escape(name)}\)", text)
        assert m is not None, f"{page} does not show {name}"
        assert COMMAND.search(text[m.end() : m.end() + 1200]), f"{page}: no command after {name}"


def test_corridor_points_are_the_suites_starts(tmp_path: Path) -> None:
    suite = ev.select(ev.load_suite("public"), per_severity=5)
    pts = figures.corridor_points(suite)
    (h0, h1), (m0, m1) = (
        _core.CONDITION_SETS["realistic"]["altitude"],
        _core.CONDITION_SETS["realistic"]["mach"],
    )
    assert len(pts["mach"]) == 20 and np.all((h0 <= pts["altitude"]) & (pts["altitude"] <= h1))
    assert np.all((m0 - 1e-9 <= pts["mach"]) & (pts["mach"] <= m1 + 1e-9))
    for ep, h in zip(suite["episodes"], pts["altitude"], strict=True):
        assert h == pytest.approx(ep["options"]["initial"]["altitude"])
    out = tmp_path / "c.png"
    assert (
        corridor.main(["--suite", "public", "--plot", str(out)]) == 0
        and out.stat().st_size > 10_000
    )
