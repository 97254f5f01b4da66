"""``python -m hsv_env.evaluate``: one torch thread, a progress line per target, and a pooling
refusal that names the field in which two policies differ."""

from __future__ import annotations

import subprocess
import sys

import pytest

from hsv_env import evaluation as ev
from hsv_env.cli.evaluate import config_difference


def test_config_difference_names_the_field_and_ignores_unset_keys() -> None:
    a = {"policy_config": {"residual": {"base": "tsmc_smdo", "k": 0.15}, "action": None}}
    b = {"policy_config": {"residual": {"base": "tsmc_smdo", "k": 0.15}}}
    assert config_difference(a, b) is None  # "action": null is an unset option
    c = {"policy_config": {"residual": {"base": "tsmc_smdo", "k": 0.05}}}
    assert config_difference(a, c) == "policy_config.residual.k"
    assert config_difference({"x": [1, 2]}, {"x": [1, 3]}) == "x"


def test_evaluate_refusal_names_the_field() -> None:
    r = subprocess.run(
        [sys.executable, "-m", "hsv_env.evaluate", "ppo_residual", "ppo", "--episodes", "1"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert "not seeds of one configuration (policy_config." in r.stderr and "differs" in r.stderr
    assert r.stderr.count("\n") == 1


def test_evaluate_prints_progress_on_one_torch_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    import torch

    before = torch.get_num_threads()
    seen: list[int] = []
    run = ev.run_suite

    def spy(*args, **kwargs):  # type: ignore[no-untyped-def]
        seen.append(torch.get_num_threads())
        return run(*args, **kwargs)

    monkeypatch.setattr(ev, "run_suite", spy)
    lines: list[str] = []
    rows, results = ev.evaluate_policies(["ppo_residual"], "public", episodes=1,
                                         progress=lines.append)  # fmt: skip
    assert seen == [1] and torch.get_num_threads() == before
    assert lines[0] == "[1/1] ppo_residual: 4 episodes of public ..."
    assert lines[1].startswith("[1/1] ppo_residual: done in ") and "4 of 4 flown" in lines[1]
    assert len(results[0]) == 4 and rows[0]["episodes"] == 1
