"""The oracle floor's results on the shipped suites (docs/benchmark.md §4): made once by one
command, read by every bench run.

The oracle plans on copies of the plant at every control step (``src/planner.rs``); flying a
suite costs minutes of CPU per thousand episodes, so ``python -m hsv_env.oracle --suite NAME``
flies it (on Ray workers: a local instance on the loopback interface, or a cluster with
``--address``) and writes ``oracle_<suite>.json`` beside the suite files. The file records the
command, the planner's settings, the physics version of the core (``_core.PHYSICS_VERSION``)
and, per episode, a digest of its options with its metrics. [`load`][hsv_env.oracle_results.load] returns the results of
a suite's episodes only when every episode is in the file with the same options digest under the
same physics version, so a changed suite, episode or physics is flown again, never read stale.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from pathlib import Path
from typing import Any

from . import _core, cluster, rollout
from .controllers import Oracle
from .errors import InvalidInputError
from .files import read_text, write_text
from .suites import PACKAGE_DIR, SUITES, build_spec, check_per_group, tuning

#: What the results file's ``format`` says.
FORMAT = "hsv_env oracle results"
#: Episodes per Ray task.
DEFAULT_CHUNK = 25
#: Largest results file read (bytes).
MAX_BYTES = 64 * 1024 * 1024


def path_of(suite_name: str, directory: Path | None = None) -> Path:
    """Where the results of suite ``suite_name`` live (the package's suite folder by default)."""
    if not isinstance(suite_name, str) or not suite_name.isidentifier():
        raise InvalidInputError(f"suite: {suite_name!r} is not a suite name")
    return (PACKAGE_DIR if directory is None else Path(directory)) / f"oracle_{suite_name}.json"


def episode_digest(episode: dict[str, Any]) -> str:
    """SHA-256 of an episode's id and options (canonical JSON)."""
    text = json.dumps([episode["id"], episode["options"]], sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def suite_digest(suite: dict[str, Any]) -> str:
    """SHA-256 of a suite's episodes (their ids and options, in order)."""
    h = hashlib.sha256()
    for ep in suite["episodes"]:
        h.update(episode_digest(ep).encode())
    return h.hexdigest()


def _row(r: rollout.EpisodeResult, digest: str) -> dict[str, Any]:
    d = dataclasses.asdict(r)
    d.pop("trajectory", None)
    d["digest"] = digest
    return d


def _result(row: dict[str, Any]) -> rollout.EpisodeResult:
    names = {f.name for f in dataclasses.fields(rollout.EpisodeResult)} - {"trajectory"}
    return rollout.EpisodeResult(**{k: v for k, v in row.items() if k in names})


def _fly_chunk(episodes: list[dict[str, Any]], suite: dict[str, Any]) -> list[dict[str, Any]]:
    """One Ray task: the oracle on a chunk of a suite's episodes (batched, one thread)."""
    part = {**suite, "episodes": episodes}
    results = rollout.run_suite(Oracle(), part)
    return [_row(r, episode_digest(e)) for r, e in zip(results, episodes, strict=True)]


def fly(
    suite: dict[str, Any],
    *,
    address: str | None = None,
    num_cpus: int | None = None,
    chunk: int = DEFAULT_CHUNK,
    local: bool = False,
    progress: Any = None,
) -> list[dict[str, Any]]:
    """The oracle's per-episode rows on every episode of ``suite``, in suite order: chunks of
    ``chunk`` episodes as Ray tasks (``local``: in this process)."""
    eps = list(suite["episodes"])
    if isinstance(chunk, bool) or not isinstance(chunk, int) or not 1 <= chunk <= 10_000:
        raise InvalidInputError(f"chunk: expected an integer in [1, 10000], got {chunk!r}")
    parts = [eps[i : i + chunk] for i in range(0, len(eps), chunk)]
    rows: list[list[dict[str, Any]]] = [[] for _ in parts]
    if local:
        for i, p in enumerate(parts):
            rows[i] = _fly_chunk(p, suite)
            if progress is not None:
                progress(len(p))
        return [r for part in rows for r in part]
    import os

    import ray

    os.environ.setdefault("RAYON_NUM_THREADS", "1")
    started = cluster.init(address, num_cpus)
    try:
        task = ray.remote(num_cpus=1, max_retries=2)(_fly_chunk)
        refs = {task.remote(p, suite): i for i, p in enumerate(parts)}
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                i = refs[ref]
                rows[i] = ray.get(ref)
                if progress is not None:
                    progress(len(parts[i]))
    finally:
        if started:
            cluster.shutdown()
    return [r for part in rows for r in part]


def document(
    suite: dict[str, Any], rows: list[dict[str, Any]], command: str, seconds: float
) -> dict[str, Any]:
    """The results file's content."""
    return {
        "format": FORMAT,
        "suite": suite.get("name"),
        "suite_sha256": suite_digest(suite),
        "physics_version": _core.PHYSICS_VERSION,
        "planner": Oracle().settings(),
        "command": command,
        "cpu": rollout.cpu_model(),
        "seconds": round(seconds, 1),
        "episodes": rows,
    }


def read(path: Path) -> dict[str, Any]:
    """A results file, checked for its shape."""
    try:
        doc = json.loads(read_text(Path(path), "oracle results", MAX_BYTES))
    except RecursionError:
        raise InvalidInputError(f"{path}: JSON nested too deeply") from None
    except ValueError as e:
        raise InvalidInputError(f"{path}: not readable JSON ({e})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise InvalidInputError(f"{path}: not an oracle results file")
    if not isinstance(doc.get("episodes"), list):
        raise InvalidInputError(f"{path}: episodes: expected a list")
    return doc


def load(
    suite: dict[str, Any], directory: Path | None = None
) -> list[rollout.EpisodeResult] | None:
    """The oracle's results on ``suite``'s episodes from its results file, or ``None`` when the
    file is missing, records another physics version, or lacks an episode (same id and
    options) of ``suite``."""
    path = path_of(str(suite.get("name")), directory)
    if not path.is_file():
        return None
    doc = read(path)
    if doc.get("physics_version") != _core.PHYSICS_VERSION:
        return None
    by_id = {r.get("id"): r for r in doc["episodes"] if isinstance(r, dict)}
    out = []
    for ep in suite["episodes"]:
        row = by_id.get(ep["id"])
        if row is None or row.get("digest") != episode_digest(ep):
            return None
        out.append(_result(row))
    return out


def make(
    suite: dict[str, Any],
    out: Path,
    command: str,
    **fly_kwargs: Any,
) -> dict[str, Any]:
    """Flies the oracle on ``suite`` and writes its results file to ``out``; returns it."""
    t0 = time.perf_counter()
    rows = fly(suite, **fly_kwargs)
    doc = document(suite, rows, command, time.perf_counter() - t0)
    write_text(Path(out), json.dumps(doc, indent=0) + "\n", "oracle results")
    return doc


#: The planner settings that act only while a surface is faulty (the truth says it is stuck, or
#: weaker than ``weak_effectiveness``): on a suite without faults they change no action.
FAULT_SETTINGS = ("stuck_blocks", "weak_effectiveness")
#: The planner settings read on the attitude task only (the core's): on a rate-task suite they
#: change no action.
ATTITUDE_SETTINGS: tuple[str, ...] = tuple(_core.PLANNER_ATTITUDE_KEYS)


def acting_settings(settings: dict[str, Any], suite: dict[str, Any]) -> dict[str, Any]:
    """The planner ``settings`` that act on ``suite``'s episodes: all of them but
    ``ATTITUDE_SETTINGS`` on a rate-task suite, and but ``FAULT_SETTINGS`` too when no episode
    has a fault (so that results flown before a change of those still stand for a suite they
    cannot touch)."""
    faulty = any(
        (e.get("options", {}).get("fault") or {}).get("kind", "none") != "none"
        for e in suite["episodes"]
    )
    idle = () if suite.get("env_id") == rollout.ATTITUDE_ENV_ID else ATTITUDE_SETTINGS
    if not faulty:
        idle = (*idle, *FAULT_SETTINGS)
    return {k: v for k, v in settings.items() if k not in idle}


#: Seeds of the planner's tuning episodes: fault kind j, episode k uses seed
#: ``TUNING_SEED_BASE + 1000·j + k`` (tuning seeds, disjoint from every shipped suite and from
#: the faults grid's).
TUNING_SEED_BASE = 900_000


def tuning_suite(kind: str, n: int) -> dict[str, Any]:
    """``n`` tuning episodes of HSVCentroidFaults-v0 with the fault kind ``kind`` (the planner's
    settings are chosen on these, never on a shipped suite)."""
    spec = dataclasses.replace(SUITES["faults"], name="oracle-tuning", seed_base=TUNING_SEED_BASE,
                               shipped=False, per_group=check_per_group(n, "--episodes"))  # fmt: skip
    if kind not in spec.groups:
        raise InvalidInputError(f"kind: {kind!r} is not one of {', '.join(spec.groups)}")
    suite = build_spec(spec)
    suite["episodes"] = [e for e in suite["episodes"] if e["fault"] == kind]
    return suite


def compare_settings(suite: dict[str, Any], variants: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The oracle with each of ``variants`` (planner settings) on ``suite``'s episodes: per
    variant its ``settings``, ``successes``, ``episodes``, ``seconds``, the ids it fails
    (``failed``) and ``mean_rms``, the mean ``rms_after_onset`` (°/s) over the episodes that
    every variant flies."""
    runs = []
    with tuning():
        for v in variants:
            t0 = time.perf_counter()
            runs.append((v, rollout.run_suite(Oracle(**v), suite), time.perf_counter() - t0))
    both = [all(r[1][i].success for r in runs) for i in range(len(suite["episodes"]))]
    out = []
    for v, res, dt in runs:
        rms = [r.metrics["rms_after_onset"] for r, b in zip(res, both, strict=True) if b]
        out.append({"settings": v, "successes": sum(r.success for r in res),
                    "episodes": len(res), "seconds": round(dt, 1),
                    "failed": [r.id for r in res if not r.success],
                    "mean_rms": sum(rms) / len(rms) if rms else float("nan")})  # fmt: skip
    return out


__all__ = [
    "ATTITUDE_SETTINGS", "DEFAULT_CHUNK", "FAULT_SETTINGS", "FORMAT", "TUNING_SEED_BASE", "acting_settings", "compare_settings", "tuning_suite", "document", "episode_digest", "fly", "load", "make", "path_of",
    "read", "suite_digest",
]  # fmt: skip
