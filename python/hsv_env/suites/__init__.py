"""Scenario suites: fixed lists of fully specified episodes (docs/benchmark.md §3.3).

:data:`SUITES` is the one registry of the suites: each :class:`SuiteSpec` says how its episodes
are drawn (condition set, groups, episodes per group, seeds). The shipped ones (``public``,
``ideal``) are test sets, stored as ``<name>.json`` in this package; ``tune`` is the tuning
split, drawn with seeds of its own and never shipped. :func:`build` draws any of them
deterministically; ``python -m hsv_env.suites.generate`` rebuilds the files.

**Seeds** (the tuning split of docs/benchmark.md §3.3). Episode k of group j (severities in the
order nominal, mild, moderate, severe) uses the seed ``base + 1000·j + k``: base 1000 for the
shipped suites (seeds below :data:`TUNING_SEED_MIN`), 800 000 for ``tune``; the training
validation of ``train/train_ppo.py`` uses base 900 000. Every gain preset, hyperparameter,
checkpoint and shipped seed is chosen on episodes with seeds of at least
:data:`TUNING_SEED_MIN`, and while a tuning context is active (:func:`hsv_env.tuning.tuning`)
the suite runners refuse any other episode.

Adding a suite (for instance ``faults``, grouped by fault kind under HSVCentroidFaults-v0's
distribution) is one entry of :data:`SUITES`: its groups, its env id and the env keywords that
draw one group (``group_kwargs``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: Severities, in the order of the core (the groups of the severity suites).
from .._core import MAX_EPISODE_STEPS, SEVERITIES

#: The packaged suites' directory.
PACKAGE_DIR = Path(__file__).resolve().parent
#: Seeds at or above this belong to tuning episodes (``tune`` split, training validation).
TUNING_SEED_MIN = 800_000
#: Seeds of the shipped suites stay below this.
SHIPPED_SEED_MAX = 100_000


def _severity_kwargs(conditions: str) -> Callable[[str], dict[str, Any]]:
    return lambda group: {"severity": group, "conditions": conditions}


@dataclass(frozen=True)
class SuiteSpec:
    """How a suite's episodes are drawn: ``per_group`` episodes of each of ``groups``, episode
    k of group j reset with seed ``seed_base + 1000·j + k`` in ``env_id`` made with
    ``group_kwargs(group)``."""

    name: str
    conditions: str
    per_group: int
    seed_base: int
    shipped: bool
    groups: tuple[str, ...] = tuple(SEVERITIES)
    group_key: str = "severity"
    env_id: str = "HSVCentroid-v0"
    group_kwargs: Callable[[str], dict[str, Any]] | None = field(default=None, compare=False)

    def kwargs(self, group: str) -> dict[str, Any]:
        f = self.group_kwargs or _severity_kwargs(self.conditions)
        return f(group)

    def seed(self, group_index: int, k: int) -> int:
        if not 0 <= k < 1000:
            raise ValueError(f"per_group: at most 1000 episodes per group, got index {k}")
        return self.seed_base + 1000 * group_index + k


#: The suites, by name: the shipped test sets and the tuning split.
SUITES: Mapping[str, SuiteSpec] = {
    "public": SuiteSpec("public", "realistic", 250, 1000, shipped=True),
    "ideal": SuiteSpec("ideal", "ideal", 100, 1000, shipped=True),
    "tune": SuiteSpec("tune", "realistic", 100, TUNING_SEED_MIN, shipped=False),
}
#: Names of the suites that ship with the package (test sets: never tuned on).
SHIPPED: tuple[str, ...] = tuple(n for n, s in SUITES.items() if s.shipped)


def build(name: str, per_group: int | None = None) -> dict[str, Any]:
    """The suite ``name`` of :data:`SUITES` (``per_group`` episodes per group, default the
    spec's), every episode with its fully resolved options (``info["scenario"]``)."""
    import gymnasium as gym

    from ..registration import register

    register()

    if name not in SUITES:
        raise ValueError(f"suite: {name!r} is not one of {', '.join(SUITES)}")
    spec = SUITES[name]
    n = spec.per_group if per_group is None else int(per_group)
    if not 1 <= n <= 1000:
        raise ValueError(f"per_group: must be in [1, 1000], got {n}")
    episodes = []
    for j, group in enumerate(spec.groups):
        env = gym.make(spec.env_id, **spec.kwargs(group)).unwrapped
        for k in range(n):
            seed = spec.seed(j, k)
            _, info = env.reset(seed=seed)
            episodes.append({"id": f"{group}-{k:03d}", spec.group_key: group, "seed": seed,
                             "options": info["scenario"]})  # fmt: skip
        env.close()
    return {
        "name": name,
        "version": 3,
        "conditions": spec.conditions,
        "env_id": spec.env_id,
        "groups": list(spec.groups),
        "group_key": spec.group_key,
        "generator": "python -m hsv_env.suites.generate",
        "episode_steps": MAX_EPISODE_STEPS,
        "episodes": episodes,
    }
