"""``--help`` of every command line describes every option and states its default."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import check_help as check

ROOT = Path(__file__).resolve().parents[2]
MODULES = [
    "hsv_env.bench", "hsv_env.compare", "hsv_env.scenario", "hsv_env.zero_input", "hsv_env.perf",
    "hsv_env.suites.generate", "hsv_env.campaign", "hsv_env.evaluate", "hsv_env.train.tune",
    "hsv_env.train.report",
]  # fmt: skip


@pytest.mark.parametrize("module", MODULES)
def test_help_states_every_default(module: str, capsys: pytest.CaptureFixture[str]) -> None:
    mod = importlib.import_module(module)
    with pytest.raises(SystemExit) as e:
        mod.main(["--help"])
    assert e.value.code == 0
    check(capsys.readouterr().out)


def test_training_script_help() -> None:
    r = subprocess.run(
        [sys.executable, "-m", "hsv_env.train", "--help"],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    check(r.stdout)


def test_check_catches_an_undocumented_option() -> None:
    with pytest.raises(AssertionError):
        check("usage: x\n\noptions:\n  -h, --help  show\n  --a A  the a value of it\n  --b B\n  --c C  c c c\n")
