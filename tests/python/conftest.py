"""Shared helpers and fixtures of the Python tests (headless: matplotlib uses Agg)."""

from __future__ import annotations

import os
import re

os.environ["MPLBACKEND"] = "Agg"  # headless, whatever the caller set

from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

#: Keys of a step's info that hold per-step physics (the single env's record).
RECORD_KEYS = (
    "t",
    "rate",
    "rate_ref",
    "rate_error",
    "shift",
    "alpha",
    "beta",
    "mu",
    "mach",
    "altitude",
    "deflection",
)


def assert_same(a: Any, b: Any, path: str = "") -> None:
    """Bitwise equality of nested dicts / lists / arrays / scalars (NaN equal to NaN)."""
    if isinstance(a, dict):
        assert isinstance(b, dict), f"{path}: {type(b)} is not a dict"
        assert a.keys() == b.keys(), f"{path}: keys {sorted(a)} != {sorted(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)) and not isinstance(b, np.ndarray):
        assert len(a) == len(b), f"{path}: length {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        x, y = np.asarray(a), np.asarray(b)
        assert x.shape == y.shape, f"{path}: shape {x.shape} != {y.shape}"
        assert x.dtype == y.dtype, f"{path}: dtype {x.dtype} != {y.dtype}"
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f"{path}: {x} != {y}"
    else:
        assert type(a) is type(b) or (np.isscalar(a) and np.isscalar(b)), (
            f"{path}: {type(a)} != {type(b)}"
        )
        assert a == b or (a != a and b != b), f"{path}: {a!r} != {b!r}"


def rollout(env: Any, actions: np.ndarray, reset_on_done: bool = True) -> list[tuple]:
    """Steps ``env`` (already reset) with ``actions``; an ending episode is followed by
    ``env.reset()`` (no seed) when ``reset_on_done``. Returns every output."""
    out = []
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append(("step", obs, reward, terminated, truncated, info))
        if (terminated or truncated) and reset_on_done:
            obs, info = env.reset()
            out.append(("reset", obs, info))
    return out


def random_actions(seed: int, n: int, shape: tuple[int, ...] = (3,), scale: float = 1.0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-scale, scale, (n, *shape)).astype(np.float32)


@pytest.fixture
def actions() -> np.ndarray:
    """300 random actions in [-1, 1]^3 (float32)."""
    return random_actions(12345, 300)


@pytest.fixture(scope="module")
def local_ray():
    """A local Ray with 2 CPUs for the module's tests, on the loopback interface
    (:func:`hsv_env.cluster.init`; the one already running, if any)."""
    ray = pytest.importorskip("ray")
    from hsv_env import cluster

    started = cluster.init(num_cpus=2)
    yield ray
    if started:
        cluster.shutdown()


def option_blocks(text: str) -> dict[str, str]:
    """Each option's help text in an argparse ``--help`` (the lines from its name to the next)."""
    body = text.split("options:", 1)[1]
    blocks: dict[str, str] = {}
    current = None
    for line in body.splitlines():
        m = re.match(r"^  (-\w, )?(--[\w-]+)", line)
        if m:
            current = m.group(2)
            blocks[current] = line[m.end() :]
        elif current is not None:
            blocks[current] += " " + line.strip()
    return {k: " ".join(v.split()) for k, v in blocks.items()}


def check_help(text: str) -> None:
    """Every option of a ``--help`` is described (three words or more) and states its default."""
    blocks = option_blocks(text)
    assert len(blocks) >= 3, text
    for opt, help_text in blocks.items():
        if opt == "--help":
            continue
        words = help_text.split()
        described = len([w for w in words if not w.isupper()]) >= 3
        assert described, (opt, help_text)
        assert "(default" in help_text or "required" in help_text, (opt, help_text)
        # stated once, and never empty ("(default: )" of an empty list)
        assert help_text.count("default:") <= 1, (opt, help_text)
        assert "(default: )" not in help_text, (opt, help_text)
