"""The golden actions of the packaged policies: fixed inputs and the actions the policy network
(``hsv_env._core.PolicyNet``, the crate's arithmetic) gives them, as float32 hex strings, bit
for bit the same on every CPU. ``tests/python/test_safe_loading.py`` checks the packaged
policies against the file; after a deliberate change of the weights or of the arithmetic,
regenerate it with

    python -m hsv_env.policies.golden --out tests/python/data/packaged_policy_actions.json

The inputs are normal draws (numpy's PCG64, seed [`SEED`][hsv_env.policies.golden.SEED], scale [`SCALE`][hsv_env.policies.golden.SCALE]: the range of
normalised observations, clipped at ±10) of [`ROWS`][hsv_env.policies.golden.ROWS] rows per policy.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from . import PACKAGED, load

SEED = 20240611
ROWS = 8
SCALE = 2.0


def inputs(obs_dim: int, seed: int = SEED) -> np.ndarray:
    """The fixed inputs (ROWS, obs_dim) float32 of a policy taking ``obs_dim`` entries."""
    rng = np.random.default_rng([seed, obs_dim])
    return np.clip(rng.normal(0.0, SCALE, (ROWS, obs_dim)), -10, 10).astype(np.float32)


def record() -> dict[str, Any]:
    """``{name: {"inputs": [...], "actions_hex": [...]}}`` for every packaged policy."""
    out: dict[str, Any] = {}
    for name in sorted(PACKAGED):
        net = load(name).model
        x = inputs(net.spec["obs_dim"])
        a, _ = net.predict(x, deterministic=True)
        out[name] = {
            "inputs": x.tolist(),
            "actions_hex": [[float(v).hex() for v in row] for row in a],
        }
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m hsv_env.policies.golden", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--out", type=Path, required=True, help="the JSON file to write (required)")
    args = ap.parse_args(argv)
    args.out.write_text(json.dumps(record(), indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
