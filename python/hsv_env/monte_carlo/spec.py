"""What a campaign flies: its specification (`CampaignSpec`) and its episodes, each a pure
function of the campaign's seed and the episode's index. Part of [`hsv_env.monte_carlo`][hsv_env.monte_carlo]."""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from typing import Any

from .. import _core
from .. import evaluation as ev
from ..entries import NAMES
from ..envs import HSVCentroidEnv
from ..errors import InvalidInputError

#: Condition sets (docs/benchmark.md §2), from the core.
CONDITIONS: tuple[str, ...] = tuple(_core.CONDITIONS)


#: Default episodes per chunk (from the chunk-overhead measurement in the README).
DEFAULT_CHUNK = 256


#: Default lockstep batch of the evaluator: episodes [k·batch, (k+1)·batch) fly together.
DEFAULT_BATCH = 256


#: Ray retries of a chunk whose worker died.
MAX_RETRIES = 3


#: Worst cases kept per controller.
WORST_CASES = 10


#: What ranks the successful episodes among the worst cases: the RMS error after the shift's onset
#: (docs/benchmark.md §4) where the evaluator has it, else the whole-episode RMS error.
WORST_METRIC = "rms_after_onset" if "rms_after_onset" in ev.METRICS else "rms"


#: The per-axis peak errors (p, q, r) of the evaluator, shown with each worst case.
PEAKS = tuple(m for m in ev.METRICS if m.startswith("peak"))


SPEC_VERSION = 3


#: The envs a campaign flies: ``HSVCentroid-v0`` (no fault) and ``HSVCentroidFaults-v0`` (its
#: actuator faults and delays, ``_core.FAULTS_ENV_KWARGS``; the shift severities in turn as given).
ENV_IDS: tuple[str, ...] = ("HSVCentroid-v0", "HSVCentroidFaults-v0")


#: The controller key of a policy of one's own (``policy``): it flies beside the registry's
#: entries (the shipped ``ppo`` among them) and its tables label it with its path.
POLICY_ENTRY = "policy"


#: Most episodes per controller: every result row (with its options) is kept for the tables.
MAX_EPISODES = 10**7


#: Most chunks of a campaign (all controllers): its plan, its files and their checks stay small.
MAX_CHUNKS = 100_000


#: Seeds are unsigned 64-bit integers: episode i flies seed + i, so seed + episodes - 1 < 2**64.
SEED_LIMIT = 2**64


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign flies; two runs with equal specs give equal per-episode results."""

    controllers: tuple[str, ...]
    episodes: int
    severities: tuple[str, ...]
    conditions: str
    seed: int
    chunk: int = DEFAULT_CHUNK
    policy: str | None = None
    batch: int = DEFAULT_BATCH
    version: int = field(default=SPEC_VERSION)
    env_id: str = ENV_IDS[0]
    suite: str | None = None

    def __post_init__(self) -> None:
        if self.env_id not in ENV_IDS:
            raise InvalidInputError(f"env: {self.env_id!r} is not one of {', '.join(ENV_IDS)}")
        if self.suite is not None:
            n = len(_suite_episodes(self.suite))
            if isinstance(self.episodes, int) and not 1 <= self.episodes <= n:
                raise InvalidInputError(
                    f"episodes: suite {self.suite!r} has {n} episodes, got {self.episodes}"
                )
        if not self.controllers:
            raise InvalidInputError("controllers: give at least one controller")
        if self.policy is not None and not isinstance(self.policy, str):
            raise InvalidInputError(f"policy: expected a path or null, got {self.policy!r}")
        for c in self.controllers:
            if c == POLICY_ENTRY and self.policy is not None:
                continue
            if c not in NAMES:
                raise InvalidInputError(f"controllers: {c!r} is not one of {', '.join(NAMES)}")
        if len(set(self.controllers)) != len(self.controllers):
            raise InvalidInputError(f"controllers: duplicate in {', '.join(self.controllers)}")
        if not self.severities:
            raise InvalidInputError("severity: give at least one severity (or 'all')")
        for s in self.severities:
            if s not in ev.SEVERITIES:
                raise InvalidInputError(
                    f"severity: {s!r} is not one of {', '.join(ev.SEVERITIES)}, all"
                )
        if self.conditions not in CONDITIONS:
            raise InvalidInputError(
                f"conditions: {self.conditions!r} is not one of {', '.join(CONDITIONS)}"
            )
        for name, v, low, high in (("episodes", self.episodes, 1, MAX_EPISODES),
                                   ("chunk", self.chunk, 1, MAX_EPISODES),
                                   ("seed", self.seed, 0, SEED_LIMIT - 1),
                                   ("batch", self.batch, 1, _core.MAX_BATCH_SIZE)):  # fmt: skip
            if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
                raise InvalidInputError(
                    f"{name}: expected an integer in [{low}, {high}], got {v!r}"
                )
        if self.seed + self.episodes - 1 >= SEED_LIMIT:
            raise InvalidInputError(
                f"seed: episode i flies seed + i, so seed + episodes - 1 must be below 2**64; "
                f"use a seed of at most {SEED_LIMIT - self.episodes}"
            )
        if self.policy is not None and POLICY_ENTRY not in self.controllers:
            raise InvalidInputError(
                f"controllers: a campaign with a policy flies it as the {POLICY_ENTRY!r} entry; "
                f"add {POLICY_ENTRY!r} to the controllers"
            )
        n_chunks = -(-self.episodes // self.chunk) * len(self.controllers)
        if n_chunks > MAX_CHUNKS:
            raise InvalidInputError(
                f"chunk: {self.episodes} episodes in chunks of {self.chunk} for "
                f"{len(self.controllers)} controller(s) make {n_chunks} chunks, more than "
                f"{MAX_CHUNKS}; use a chunk of at least "
                f"{-(-self.episodes * len(self.controllers) // MAX_CHUNKS)}"
            )
        if self.chunk % self.batch:
            raise InvalidInputError(
                f"chunk: must be a multiple of batch ({self.batch}), got {self.chunk}: the lockstep "
                "batches are fixed by the episode index, so that no split changes a result"
            )

    def chunks(self) -> list[tuple[str, int, int]]:
        """Every (controller, start, stop) of the campaign."""
        return [
            (c, a, min(a + self.chunk, self.episodes))
            for c in self.controllers
            for a in range(0, self.episodes, self.chunk)
        ]

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["controllers"], d["severities"] = list(self.controllers), list(self.severities)
        return d


def parse_severities(value: str | Iterable[str]) -> tuple[str, ...]:
    """``"all"``, ``"moderate,severe"`` or a list of names, in the given order."""
    items = [value] if isinstance(value, str) else list(value)
    names = [s.strip() for it in items for s in str(it).split(",") if s.strip()]
    if names == ["all"]:
        return tuple(ev.SEVERITIES)
    if "all" in names:
        raise InvalidInputError("severity: 'all' cannot be combined with other severities")
    return tuple(names)


def parse_controllers(value: str | Iterable[str]) -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else list(value)
    return tuple(s.strip() for it in items for s in str(it).split(",") if s.strip())


def conditions_kwargs(conditions: str) -> dict[str, Any]:
    """Env keyword arguments selecting a condition set (docs/benchmark.md §2)."""
    if conditions not in CONDITIONS:
        raise InvalidInputError(f"conditions: {conditions!r} is not one of {', '.join(CONDITIONS)}")
    return {"conditions": conditions}


@functools.lru_cache(maxsize=16)
def _scenario_env(severity: str, conditions: str) -> Any:
    return HSVCentroidEnv(severity=severity, **conditions_kwargs(conditions))


@functools.lru_cache(maxsize=4)
def _faults_env(severity: str, conditions: str) -> Any:
    kw = {k: v for k, v in _core.FAULTS_ENV_KWARGS.items() if k != "severity_weights"}
    return HSVCentroidEnv(severity=severity, **kw, **conditions_kwargs(conditions))


@functools.lru_cache(maxsize=4)
def _suite_episodes(name: str) -> tuple[dict[str, Any], ...]:
    """The episodes of a packaged suite, in order (a campaign's ``suite``)."""
    return tuple(ev.load_suite(name)["episodes"])


def episode_severity(spec: CampaignSpec, i: int) -> str:
    if spec.suite is not None:
        return str(_suite_episodes(spec.suite)[i]["severity"])
    return spec.severities[i % len(spec.severities)]


def episode_options(spec: CampaignSpec, i: int) -> dict[str, Any]:
    """The fully resolved reset options of episode ``i``: episode ``i`` of the campaign's suite,
    or drawn with seed ``seed + i`` from its env (a function of (seed, i) only)."""
    if not 0 <= i < spec.episodes:
        raise InvalidInputError(f"episode: must be in [0, {spec.episodes}), got {i}")
    if spec.suite is not None:
        return dict(_suite_episodes(spec.suite)[i]["options"])
    make = _faults_env if spec.env_id == ENV_IDS[1] else _scenario_env
    env = make(episode_severity(spec, i), spec.conditions)
    _, info = env.reset(seed=spec.seed + i)
    return info["scenario"]


def campaign_episodes(spec: CampaignSpec, start: int, stop: int) -> list[dict[str, Any]]:
    """Suite-style episode dicts (id, severity, seed, options) of episodes start..stop-1."""
    return [
        {"id": f"{i:07d}", "episode": i, "severity": episode_severity(spec, i),
         "seed": spec.seed + i, "options": episode_options(spec, i)}
        for i in range(start, stop)
    ]  # fmt: skip
