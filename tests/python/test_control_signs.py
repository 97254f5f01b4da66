"""The control-sign table of docs/controllers.md: generated from the model's G matrix, and the
signs it states are those of the simulated response to a small deflection."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from hsv_env import inversion
from hsv_env.envs import HSVCentroidEnv
from hsv_env.observation import PREVIOUS_ACTION

ROOT = Path(__file__).resolve().parents[2]
BLOCK = re.compile(
    r"<!-- generated:control-signs \(tests/python/test_control_signs.py\) -->\n(.*?)<!-- end generated -->",
    re.S,
)


def documented() -> str:
    m = BLOCK.search((ROOT / "docs" / "controllers.md").read_text())
    assert m is not None, "docs/controllers.md lacks the control-sign block"
    return m.group(1)


def signs(text: str) -> dict[tuple[str, str], str]:
    """(input, output) -> the sign over the corridor (+, −, ±, 0) of the documented table."""
    out = {}
    for line in text.splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        for out_name, cell in zip(inversion.SIGN_OUTPUTS, cells[1:], strict=True):
            out[(cells[0], out_name)] = cell.split()[0].rstrip(";")
    return out


def test_the_table_is_generated_from_g() -> None:
    assert documented() == inversion.control_sign_table()


def test_the_signs_are_those_of_g_at_every_start() -> None:
    table = signs(documented())
    g = inversion.control_effectiveness("realistic", 200)
    for j, u in enumerate(inversion.SIGN_INPUTS):
        for i, w in enumerate(inversion.SIGN_OUTPUTS):
            col = g[:, i, j]
            expected = {"+": np.all(col > 0), "−": np.all(col < 0), "0": np.all(col == 0)}
            assert expected.get(table[(u, w)], not (np.all(col > 0) or np.all(col < 0))), (u, w)


@pytest.mark.parametrize("j", range(3))
def test_the_simulated_response_has_the_documented_sign(j: int) -> None:
    """A step of +1° in one virtual deflection from the trim, at the paper's point: the rates
    after 50 ms move with the signs of the table (the entries that are not 0 or ±)."""
    table = signs(documented())
    kw = {"conditions": "ideal", "severity": "nominal", "max_episode_steps": 10}
    opts = {"reference": {"kind": "zero"}}

    def rates(delta: np.ndarray) -> np.ndarray:
        env = HSVCentroidEnv(**kw)
        obs, _ = env.reset(seed=0, options=opts)
        trim = obs[PREVIOUS_ACTION].astype(np.float64)
        for _ in range(5):
            obs, _, _, _, info = env.step(trim + delta)
        return np.asarray(info["rate"])

    step = np.zeros(3)
    step[j] = 1.0 / 20.0
    d = rates(step) - rates(np.zeros(3))
    for i, w in enumerate(inversion.SIGN_OUTPUTS):
        s = table[(inversion.SIGN_INPUTS[j], w)]
        if s == "+":
            assert d[i] > 0, (j, w, d)
        elif s == "−":
            assert d[i] < 0, (j, w, d)
