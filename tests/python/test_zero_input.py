"""The zero-input CLI contract: columns, units, row count, paper mode."""

from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest

from hsv_env import zero_input_response
from hsv_env.open_loop import COLUMNS

EXPECTED = "t,p,q,r,p_dot,q_dot,r_dot,alpha,beta,mu,gamma,chi,V,h,dR,dL,dr".split(",")


def _read(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def test_cli_csv_contract(tmp_path):
    out = tmp_path / "z.csv"
    png = tmp_path / "z.png"
    r = subprocess.run(
        [sys.executable, "-m", "hsv_env.zero_input", "--shift", "0.3", "0.1", "0.05",
         "--onset", "0.505", "--duration", "3", "--csv", str(out), "--plot", str(png)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert "wrote" in r.stdout
    header, data = _read(out)
    assert header == EXPECTED == list(COLUMNS)
    assert data.shape == (301, 17)  # t = 0 .. 3 s inclusive at 100 Hz
    np.testing.assert_allclose(data[:, 0], np.arange(301) * 0.01, atol=1e-12)
    last = dict(zip(header, data[-1], strict=True))
    # docs/model.md §9 zero-input vector, SI units (rad/s, rad, m/s, m)
    assert abs(last["p"] / -1.26189484 - 1) < 1e-6
    assert abs(last["beta"] / 1.56039429e-1 - 1) < 1e-6
    assert abs(last["V"] / 4586.40872 - 1) < 1e-8
    assert abs(last["h"] / 32990.967 - 1) < 1e-7
    # surfaces held at the unshifted trim (rad), δR = δL ≈ −2.5427°, rudder 0
    assert np.allclose(data[:, 14], np.radians(-2.5427), atol=1e-6)
    assert np.array_equal(data[:, 14], data[:, 15]) and np.all(data[:, 16] == 0)
    assert png.stat().st_size > 10_000


def test_cli_paper_mode(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "hsv_env.zero_input", "--paper", "--duration", "2",
         "--out", str(tmp_path)], check=True, capture_output=True,
    )  # fmt: skip
    for axis in "xyz":
        header, data = _read(tmp_path / f"zero_input_d{axis}.csv")
        assert header == EXPECTED and data.shape == (201, 17)
        assert (tmp_path / f"zero_input_d{axis}.png").exists()


def test_profiles_and_onset():
    step = zero_input_response(shift=(0.5, 0, 0), profile="step", onset=1.0, duration=2.0)
    ramp = zero_input_response(
        shift=(0.5, 0, 0), profile="ramp", onset=1.0, duration=2.0, ramp_time=1.0
    )
    sine = zero_input_response(
        shift=(0.5, 0, 0), profile="sine", onset=1.0, duration=2.0, frequency=1.0
    )
    for res in (step, ramp, sine):
        before = res["t"] < 1.0
        # nothing reacts before the onset beyond the trim drift
        assert np.max(np.abs(res["q_dot"][before])) < 1e-3
    # forward shift is nose-down (docs/model.md §6.2): q̇ < 0 just after a step
    k = np.searchsorted(step["t"], 1.0)
    assert step["q_dot"][k + 1] < -1e-2
    assert abs(ramp["q_dot"][k + 1]) < abs(step["q_dot"][k + 1])
    # symmetric shift keeps the lateral rates at zero
    assert np.max(np.abs(step["p"])) < 1e-12 and np.max(np.abs(step["r"])) < 1e-12


@pytest.mark.parametrize(
    "kwargs", [{"shift": (2.5, 0, 0)}, {"profile": "random"}, {"duration": -1}, {"shift": (1, 2)}]
)
def test_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        zero_input_response(**kwargs)
