"""Every script of examples/ runs (with few steps) and prints what it promises."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: script -> (fast arguments, a string its output must contain)
EXAMPLES = {
    "quickstart.py": (["--steps", "50"], "steps flown: 50"),
    "vector_env.py": (["--envs", "4", "--steps", "20"], "SB3 VecEnv: 4 sub-envs"),
    "score_policy.py": (["--per-severity", "1"], "my policy flew 4 of 4 episodes"),
    "rate_damper.py": (["--per-severity", "1"], "| RateDamper | 100.0"),
    "tour.py": (["--episodes", "1", "--out", "TMP"], "fault.png (episode stuck-000: stuck"),
    "compare_controllers.py": (["--per-severity", "1"], "| tsmc_smdo |"),
    "training_distribution.py": (["--envs", "4", "--episodes", "2"], "stage 2 (realistic)"),
}


def test_every_example_is_listed() -> None:
    assert sorted(p.name for p in (ROOT / "examples").glob("*.py")) == sorted(EXAMPLES)


@pytest.mark.parametrize("script", sorted(EXAMPLES))
def test_example_runs(script: str, tmp_path: Path) -> None:
    args, expected = EXAMPLES[script]
    args = [str(tmp_path) if x == "TMP" else x for x in args]
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / script), *args],
        capture_output=True, text=True, timeout=300, cwd=ROOT,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert expected in r.stdout, r.stdout


def test_tour_is_a_jupytext_script_from_gym_make_to_a_fault_figure() -> None:
    text = (ROOT / "examples" / "tour.py").read_text()
    cells = text.count("# %%")
    assert cells >= 8 and text.startswith("# %% [markdown]")
    for step in ('gym.make("HSVCentroid-v0"', 'ev.compare(RateDamper(), "public"',
                 'ev.compare(RateDamper(), "faults"', "figures.tracking_figure("):  # fmt: skip
        assert step in text, step
