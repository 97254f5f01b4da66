"""``--help`` of every command line describes every option and states its default."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import check_help as check
from conftest import option_blocks

ROOT = Path(__file__).resolve().parents[2]
MODULES = [
    "hsv_env.bench", "hsv_env.compare", "hsv_env.scenario", "hsv_env.zero_input", "hsv_env.perf",
    "hsv_env.suites.generate", "hsv_env.campaign", "hsv_env.evaluate", "hsv_env.train.tune",
    "hsv_env.train.report", "hsv_env.train.gains", "hsv_env.faults_grid",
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
        check(
            "usage: x\n\noptions:\n  -h, --help  show\n  --a A  the a value of it\n  --b B\n  --c C  c c c\n"
        )


@pytest.mark.parametrize(
    "bad", ["the a value (repeatable; default: none) (default: )", "the a value (default: )"]
)
def test_check_catches_a_default_stated_twice_or_empty(bad: str) -> None:
    with pytest.raises(AssertionError):
        check(
            f"usage: x\n\noptions:\n  -h, --help  show\n  --a A  {bad}\n  --c C  c c c (default: 1)\n"
        )


def test_one_list_syntax_across_commands() -> None:
    """Every list option takes names separated by spaces, commas or both, with one error form."""
    from hsv_env.cli._common import UsageError, names

    assert (
        names(["tsmc", "tsmc_smdo"], "--x")
        == names("tsmc,tsmc_smdo", "--x")
        == ["tsmc", "tsmc_smdo"]
    )
    assert names(["tsmc,tsmc_rbf", "ppo"], "--x", ("tsmc", "tsmc_rbf", "ppo")) == [
        "tsmc",
        "tsmc_rbf",
        "ppo",
    ]
    with pytest.raises(UsageError, match="--x: 'pid' is not one of"):
        names(["tsmc,pid"], "--x", ("tsmc",))
    with pytest.raises(UsageError, match="at least one"):
        names([","], "--x")
    # the commands with a list option all read it this way (no argparse choices on lists)
    for module in ("hsv_env.cli.bench", "hsv_env.cli.scenario", "hsv_env.cli.campaign"):
        src = Path(importlib.import_module(module).__file__).read_text()
        assert 'names(a.controllers, "--controllers"' in src, module


def test_out_is_a_folder_everywhere() -> None:
    """Every command's --out names a folder (metavar DIR); single files have their own options,
    and no command names its folder otherwise (``--out-dir``, ``--output``)."""
    import contextlib
    import io

    for module in MODULES + ["hsv_env.cli.train"]:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf), pytest.raises(SystemExit):
            importlib.import_module(module).main(["--help"])
        assert not re.search(r"--out-dir|--output\b", buf.getvalue()), module
        if "--out" in option_blocks(buf.getvalue()):
            assert re.search(r"--out\s+DIR", buf.getvalue()), module
    for module in ["hsv_env.bench", "hsv_env.compare", "hsv_env.campaign", "hsv_env.evaluate",
                   "hsv_env.train.tune", "hsv_env.train.report", "hsv_env.cli.train",
                   "hsv_env.zero_input", "hsv_env.suites.generate", "hsv_env.faults_grid",
                   "hsv_env.train.gains"]:  # fmt: skip
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf), pytest.raises(SystemExit):
            importlib.import_module(module).main(["--help"])
        blocks = option_blocks(buf.getvalue())
        assert "--out" in blocks, module
        assert re.search(r"--out\s+DIR", buf.getvalue()), (module, blocks["--out"])
