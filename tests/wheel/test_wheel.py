"""The portable wheel installs into a fresh venv without torch and flies one episode.

Run by ``make wheel-test`` (part of ``make test``), which builds the wheel with ``make wheel`` and
passes its folder in ``HSV_WHEEL_DIR``. Run directly (``pytest tests/wheel``) it builds the wheel
itself with ``make wheel``. Only the package's own dependencies (numpy, gymnasium, matplotlib, scipy) are
installed into the fresh venv.
"""

from __future__ import annotations

import configparser
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# PEP 425 tag of a portable abi3 wheel: manylinux2014 (glibc 2.17), never a tag newer than that.
TAG = re.compile(r"-cp310-abi3-manylinux2014_x86_64\.manylinux_2_17_x86_64\.whl$")

FLY = r"""
import importlib.util, sys
import gymnasium as gym
import numpy as np
import hsv_env

assert importlib.util.find_spec("torch") is None, "torch must not be installed"
assert "site-packages" in hsv_env.__file__, hsv_env.__file__
env = gym.make("HSVCentroid-v0")
obs, info = env.reset(seed=0)
ctrl = hsv_env.controllers.make("tsmc")
steps, total = 0, 0.0
while True:
    obs, reward, terminated, truncated, info = env.step(ctrl(obs).astype(np.float32))
    steps += 1
    total += reward
    if terminated or truncated:
        break
assert np.all(np.isfinite(obs)) and np.isfinite(total)
print(hsv_env.__version__, steps, terminated, truncated, info.get("termination_reason", "-"))
"""


@pytest.fixture(scope="module")
def wheel() -> Path:
    folder = os.environ.get("HSV_WHEEL_DIR")
    if folder is None:
        folder = str(ROOT / "dist")
        subprocess.run(["make", "wheel", f"WHEEL_DIR={folder}"], cwd=ROOT, check=True)
    wheels = sorted(Path(ROOT, folder).glob("hsv_env-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def cargo_version() -> str:
    text = (ROOT / "Cargo.toml").read_text()
    return re.search(r'^version = "([^"]+)"', text, re.M).group(1)


def test_wheel_is_portable(wheel: Path) -> None:
    assert TAG.search(wheel.name), wheel.name
    assert wheel.name.startswith(f"hsv_env-{cargo_version()}-")
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        wheel_meta = z.read(next(n for n in names if n.endswith(".dist-info/WHEEL"))).decode()
        license_files = [n for n in names if n.endswith("LICENSE")]
        entry_points = z.read(
            next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
        ).decode()
    assert names.count("hsv_env/_core.abi3.so") == 1
    assert "hsv_env/suites/public.json" in names
    # the package comes from python/ (pydantic-core's layout): data, policies and commands inside
    assert {"hsv_env/suites/ideal.json", "hsv_env/policies/ppo_hsvcentroid_v0.pth",
            "hsv_env/policies/ppo_hsvcentroid_v0.json", "hsv_env/policies/ppo_residual.pth",
            "hsv_env/policies/ppo_residual.json", "hsv_env/cli/__init__.py", "hsv_env/cli/_common.py",
            "hsv_env/__main__.py", "hsv_env/bench.py", "hsv_env/cli/bench.py"} <= set(names)  # fmt: skip
    assert not [n for n in names if n.startswith(("python/", "tests/", "train/"))], names
    assert "Tag: cp310-abi3-manylinux2014_x86_64" in wheel_meta
    assert license_files, names
    scripts = configparser.ConfigParser()
    scripts.read_string(entry_points)
    assert dict(scripts["console_scripts"]) == {"hsv-env": "hsv_env.cli:main"}, entry_points


def test_fresh_venv_without_torch_flies_an_episode(wheel: Path, tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    subprocess.run([str(py), "-m", "pip", "install", "-q", str(wheel)], check=True, env=env)
    run = subprocess.run(
        [str(py), "-c", FLY], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    version, steps, terminated, truncated, reason = out = run.stdout.split()
    assert version == cargo_version()
    assert (steps, terminated, truncated, reason) == ("1000", "False", "True", "-"), out
