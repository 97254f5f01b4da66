"""Scenario suites: fixed lists of fully specified episodes (docs/benchmark.md §3.3).

`SUITES` is the one registry of the suites: each [`SuiteSpec`][hsv_env.suites.SuiteSpec] says how its episodes
are drawn (condition set, groups, episodes per group, seeds). The shipped ones (``public``,
``ideal``) are test sets, stored as ``<name>.json`` in this package; ``tune`` is the tuning
split, drawn with seeds of its own and never shipped. [`build`][hsv_env.suites.build] draws any of them
deterministically; ``python -m hsv_env.suites.generate`` rebuilds the files.

**Seeds** (the tuning split of docs/benchmark.md §3.3). Episode k of group j (severities in the
order nominal, mild, moderate, severe) uses the seed ``base + 1000·j + k``: base 1000 for the
shipped suites (seeds below `TUNING_SEED_MIN`), 800 000 for ``tune``; the training
validation of ``python -m hsv_env.train`` uses base 900 000. Every gain preset, hyperparameter,
checkpoint and shipped seed is chosen on episodes with seeds of at least
`TUNING_SEED_MIN`, and while a tuning context is active (`hsv_env.tuning.tuning`)
the suite runners refuse any other episode.

Adding a suite is one entry of `SUITES`: its groups, its env id and the env keywords that
draw one group (``group_kwargs``). ``faults`` is one: 250 episodes per fault kind (none,
effectiveness, stuck, rate_limit: 1 000), grouped by kind (``group_key`` ``"fault"``), under
HSVCentroidFaults-v0's distribution. Each suite file records the benchmark version it was drawn
under (`SuiteSpec.version`): ``public`` and ``ideal`` are version 3's episodes, value for
value; ``faults`` is version 4's (docs/benchmark.md §3.2).
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym

#: Severities, in the order of the core (the groups of the severity suites).
from .._core import (
    ATTITUDE_EPISODE_STEPS,
    FAULT_KINDS,
    FAULTS_ENV_KWARGS,
    MAX_EPISODE_STEPS,
    SEVERITIES,
)
from ..errors import InvalidInputError
from ..registration import register

#: The packaged suites' directory.
PACKAGE_DIR = Path(__file__).resolve().parent
#: Seeds at or above this belong to tuning episodes (``tune`` split, training validation).
TUNING_SEED_MIN = 800_000
#: Seeds of the shipped suites stay below this.
SHIPPED_SEED_MAX = 100_000
#: Most episodes per group of a built or drawn suite: the groups' seed blocks are 1000 apart, so
#: more would reuse the next group's seeds.
MAX_PER_GROUP = 1000


def check_per_group(n: Any, what: str = "per_group") -> int:
    """``n`` if it is an integer in [1, `MAX_PER_GROUP`], else ``InvalidInputError``
    (checked before anything is drawn)."""
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_PER_GROUP:
        raise InvalidInputError(
            f"{what}: expected an integer in [1, {MAX_PER_GROUP}] (the groups' seed blocks are 1000 "
            f"apart), got {n!r}"
        )
    return n


def _severity_kwargs(conditions: str) -> Callable[[str], dict[str, Any]]:
    return lambda group: {"severity": group, "conditions": conditions}


@dataclass(frozen=True)
class SuiteSpec:
    """How a suite's episodes are drawn: ``per_group`` episodes of each of ``groups``, episode
    k of group j reset with seed ``seed_base + 1000·j + k`` in ``env_id`` made with
    ``group_kwargs(group)``; ``version`` is the benchmark version of its distribution, recorded
    in the file."""

    name: str
    conditions: str
    per_group: int
    seed_base: int
    shipped: bool
    groups: tuple[str, ...] = tuple(SEVERITIES)
    group_key: str = "severity"
    env_id: str = "HSVCentroid-v0"
    version: int = 3
    group_kwargs: Callable[[str], dict[str, Any]] | None = field(default=None, compare=False)
    #: Control steps of an episode (the task's: 1000 rates, 2000 attitude).
    episode_steps: int = MAX_EPISODE_STEPS

    def kwargs(self, group: str) -> dict[str, Any]:
        f = self.group_kwargs or _severity_kwargs(self.conditions)
        return f(group)

    def seed(self, group_index: int, k: int) -> int:
        if not 0 <= k < 1000:
            raise ValueError(f"per_group: at most 1000 episodes per group, got index {k}")
        return self.seed_base + 1000 * group_index + k


#: The fault kinds of the ``faults`` suite: those HSVCentroidFaults-v0 draws (the core's
#: ``FAULTS_ENV_KWARGS``: every kind, 25 % each, docs/benchmark.md §3.2 version 4).
FAULTS_SUITE_KINDS: tuple[str, ...] = tuple(
    k for k in FAULT_KINDS if FAULTS_ENV_KWARGS["fault_weights"][k] > 0
)


def _fault_kwargs(group: str) -> dict[str, Any]:
    """HSVCentroidFaults-v0's distribution with the fault kind fixed to ``group``."""
    return {"fault_weights": {group: 1.0}}


#: The attitude task's env (docs/attitude.md).
ATTITUDE_ENV_ID = "HSVCentroidAttitude-v0"


def _attitude_fault_kwargs(group: str) -> dict[str, Any]:
    """HSVCentroidFaults-v0's distribution (shift severities, delay) with the fault kind fixed
    to ``group``, on the attitude task."""
    return {**dict(FAULTS_ENV_KWARGS), "fault_weights": {group: 1.0}}


#: The suites, by name: the shipped test sets and the tuning split. ``faults`` groups its
#: episodes by fault kind (docs/benchmark.md §3.2), each drawn from HSVCentroidFaults-v0 with
#: that kind; its seeds (base 10 000) are disjoint from the severity suites'.
SUITES: Mapping[str, SuiteSpec] = {
    "public": SuiteSpec("public", "realistic", 250, 1000, shipped=True),
    "ideal": SuiteSpec("ideal", "ideal", 100, 1000, shipped=True),
    "faults": SuiteSpec(
        "faults",
        "realistic",
        250,
        10_000,
        shipped=True,
        groups=FAULTS_SUITE_KINDS,
        group_key="fault",
        env_id="HSVCentroidFaults-v0",
        version=4,
        group_kwargs=_fault_kwargs,
    ),
    "tune": SuiteSpec("tune", "realistic", 100, TUNING_SEED_MIN, shipped=False),
    # the attitude task (docs/attitude.md): its own seeds, disjoint from the rate suites'
    "attitude": SuiteSpec(
        "attitude", "realistic", 250, 20_000, shipped=True, env_id=ATTITUDE_ENV_ID, version=4,
        episode_steps=ATTITUDE_EPISODE_STEPS,
    ),
    "attitude_faults": SuiteSpec(
        "attitude_faults", "realistic", 250, 30_000, shipped=True, groups=FAULTS_SUITE_KINDS,
        group_key="fault", env_id=ATTITUDE_ENV_ID, version=4,
        group_kwargs=_attitude_fault_kwargs, episode_steps=ATTITUDE_EPISODE_STEPS,
    ),
    "attitude_tune": SuiteSpec(
        "attitude_tune", "realistic", 50, TUNING_SEED_MIN + 10_000, shipped=False,
        env_id=ATTITUDE_ENV_ID, version=4, episode_steps=ATTITUDE_EPISODE_STEPS,
    ),
    "attitude_faults_tune": SuiteSpec(
        "attitude_faults_tune", "realistic", 50, TUNING_SEED_MIN + 20_000, shipped=False,
        groups=FAULTS_SUITE_KINDS, group_key="fault", env_id=ATTITUDE_ENV_ID, version=4,
        group_kwargs=_attitude_fault_kwargs, episode_steps=ATTITUDE_EPISODE_STEPS,
    ),
}  # fmt: skip
#: Names of the suites that ship with the package (test sets: never tuned on).
SHIPPED: tuple[str, ...] = tuple(n for n, s in SUITES.items() if s.shipped)
#: The shipped suites of the rate task, whose oracle results file ships beside them
#: (``oracle_<name>.json``, docs/benchmark.md §4); the attitude suites have none: their bench
#: flies the oracle beside the other entries (docs/attitude.md).
ORACLE_SUITES: tuple[str, ...] = tuple(n for n in SHIPPED if SUITES[n].env_id != ATTITUDE_ENV_ID)


# --------------------------------------------------------------------------- the tuning guard
_STATE = threading.local()


def active() -> str | None:
    """The name of the active tuning context, or ``None``."""
    stack = getattr(_STATE, "stack", [])
    return stack[-1] if stack else None


@contextlib.contextmanager
def tuning(name: str = "tuning") -> Iterator[None]:
    """A tuning context (nested ones stack): shipped suites are refused inside it."""
    stack = getattr(_STATE, "stack", None)
    if stack is None:
        stack = _STATE.stack = []
    stack.append(name)
    try:
        yield
    finally:
        stack.pop()


def check_episodes(episodes: Sequence[Mapping[str, Any]], where: str = "suite") -> None:
    """Inside a tuning context, refuses any episode without a tuning seed."""
    ctx = active()
    if ctx is None:
        return
    for ep in episodes:
        seed = ep.get("seed") if isinstance(ep, Mapping) else None
        if not isinstance(seed, int) or seed < TUNING_SEED_MIN:
            raise InvalidInputError(
                f"suite: {where} episode {ep.get('id', '?') if isinstance(ep, Mapping) else '?'} (seed {seed}) "
                f"is not a tuning episode, and {ctx} may only fly seeds >= {TUNING_SEED_MIN} "
                "(docs/benchmark.md §3.3: a shipped suite is a test set; tune on the 'tune' split)"
            )


def check_suite_name(name: str) -> None:
    """Inside a tuning context, refuses a shipped suite by name."""
    ctx = active()
    if ctx is not None and name in SHIPPED:
        raise InvalidInputError(
            f"suite: {name!r} is a shipped test suite and cannot be read inside {ctx} "
            "(docs/benchmark.md §3.3); tune on the 'tune' split"
        )


# --------------------------------------------------------------------------- drawing
def build(name: str, per_group: int | None = None) -> dict[str, Any]:
    """The suite ``name`` of `SUITES` (``per_group`` episodes per group, default the
    spec's), every episode with its fully resolved options (``info["scenario"]``)."""
    if name not in SUITES:
        raise ValueError(f"suite: {name!r} is not one of {', '.join(SUITES)}")
    spec = SUITES[name]
    n = spec.per_group if per_group is None else check_per_group(per_group)
    return build_spec(dataclasses.replace(spec, per_group=n))


def build_spec(spec: SuiteSpec) -> dict[str, Any]:
    """The suite that ``spec`` describes, every episode with its fully resolved options."""
    register()
    name, n = spec.name, spec.per_group
    episodes = []
    for j, group in enumerate(spec.groups):
        env = gym.make(spec.env_id, **spec.kwargs(group)).unwrapped
        for k in range(n):
            seed = spec.seed(j, k)
            _, info = env.reset(seed=seed)
            ep = {"id": f"{group}-{k:03d}", spec.group_key: group, "seed": seed}
            if spec.group_key != "severity":  # every episode names its shift severity
                ep["severity"] = info["scenario"]["severity"]
            episodes.append({**ep, "options": info["scenario"]})
        env.close()
    return {
        "name": name,
        "version": spec.version,
        "conditions": spec.conditions,
        "env_id": spec.env_id,
        "groups": list(spec.groups),
        "group_key": spec.group_key,
        "generator": "python -m hsv_env.suites.generate",
        "episode_steps": spec.episode_steps,
        "episodes": episodes,
    }
