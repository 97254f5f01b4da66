"""Scenario suites: fixed lists of fully specified episodes (docs/benchmark.md §3).

Two suites ship (docs/benchmark.md §3): ``public`` (``realistic`` conditions, the benchmark) and
``ideal`` (``ideal`` conditions, the paper's setting and the version-1 results). Episode k of
severity s uses seed ``base[s] + k`` (base = 1000, 2000, 3000, 4000 for nominal, mild, moderate,
severe) in both; the env draws its scenario from that seed under the suite's condition set, and
the fully resolved options (``info["scenario"]``: shift, reference, conditions, initial
condition, uncertainty, sensors, episode seed: every drawn quantity) are stored. Replaying an
entry is ``env.reset(options=entry["options"])``; the seed is kept for provenance. The ideal
draws sit at the version-1 stream positions, so ``ideal`` regenerates the version-1 public suite
value for value (plus its ``conditions`` and perfect ``sensors``).

The shipped ``public.json`` and ``ideal.json`` are :func:`build`'s; rebuild them with
``python -m hsv_env.suites.generate``.
"""

from __future__ import annotations

from pathlib import Path

from .. import _core

SEVERITY_BASE = {"nominal": 1000, "mild": 2000, "moderate": 3000, "severe": 4000}
#: Most episodes per severity of a built or drawn suite: the severities' seed blocks are 1000
#: apart, so more would reuse the next severity's seeds.
MAX_PER_SEVERITY = 1000


def check_per_severity(n: int, what: str = "per_severity") -> int:
    """``n`` if it is an integer in [1, :data:`MAX_PER_SEVERITY`], else ``InvalidInputError``."""
    from ..errors import InvalidInputError

    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_PER_SEVERITY:
        raise InvalidInputError(
            f"{what}: expected an integer in [1, {MAX_PER_SEVERITY}] (the severities' seed blocks are "
            f"1000 apart), got {n!r}"
        )
    return n
#: Suite name -> condition set.
SUITES = {"public": "realistic", "ideal": "ideal"}
#: The packaged suites' directory.
PACKAGE_DIR = Path(__file__).resolve().parent


def build(per_severity: int = 25, name: str = "public", conditions: str | None = None) -> dict:
    """The suite ``name`` (its condition set unless ``conditions`` is given)."""
    from ..envs import HSVCentroidEnv

    check_per_severity(per_severity)
    cond = SUITES.get(name, "realistic") if conditions is None else conditions
    episodes = []
    for severity, base in SEVERITY_BASE.items():
        env = HSVCentroidEnv(severity=severity, conditions=cond)
        for k in range(per_severity):
            seed = base + k
            _, info = env.reset(seed=seed)
            episodes.append(
                {"id": f"{severity}-{k:03d}", "severity": severity, "seed": seed,
                 "options": info["scenario"]}
            )  # fmt: skip
    return {
        "name": name,
        "version": 2,
        "conditions": cond,
        "env_id": "HSVCentroid-v0",
        "generator": "python -m hsv_env.suites.generate",
        "episode_steps": _core.MAX_EPISODE_STEPS,
        "episodes": episodes,
    }
