"""Monte-Carlo campaigns on Ray (docs/benchmark.md §4–§5); the command is ``python -m hsv_env.campaign``.

    python -m hsv_env.campaign --controllers tsmc,tsmc_smdo,ppo --episodes 10000 \\
        --severity all --conditions realistic --seed 0 --out campaigns/c0 [--address auto]

**Episodes.** Episode i (0 ≤ i < N) of a campaign with seed S has the severity
``severities[i % len(severities)]`` and the scenario that HSVCentroid-v0 (that severity, the
campaign's conditions) draws when reset with ``seed = S + i``: its fully resolved
``info["scenario"]``, stored with every result so that the episode replays bit for bit
([`replay`][hsv_env.monte_carlo.replay]). Every controller flies the same N episodes (a paired comparison). Episode i
depends on (S, i) only, so any chunk can be rerun alone and the result does not depend on how the
campaign is split or on the number of workers.

**Batches.** Inside a chunk the evaluator flies episodes in lockstep batches fixed by the episode
index, [k·batch, (k+1)·batch), and a chunk is a whole number of batches. A learned policy's
batched forward pass (torch) rounds differently for different batch sizes (about 1e-8 °/s in the
RMS error), so fixing the batches by the index is what makes every result bit-identical for any
chunk size and any number of workers (the sliding-mode controllers are row-independent anyway).

**Chunks.** The campaign is split into chunks of ``chunk`` consecutive episodes of one
controller (a multiple of ``batch``). A chunk runs the batched Rust evaluator ([`hsv_env.evaluation.run_batched`][hsv_env.evaluation.run_batched], the
one the bench uses) and returns one row per episode (the metrics of docs/benchmark.md §4). On the
``ray`` backend a chunk is a Ray task (one CPU, retried by Ray when its worker dies:
``max_retries``); on the ``local`` backend the same function runs in this process. Each finished
chunk is written by the driver to ``<out>/chunks/<controller>-<start>-<stop>.parquet`` (write to a
temporary name, then an atomic rename), so a rerun with the same ``--out`` skips finished chunks.
Policies are built once per worker process (a per-process cache): the PPO policy is loaded once
per worker, not once per episode or chunk.

**Outputs** in ``<out>``: ``campaign.json`` (the campaign's specification; a rerun must match it),
``chunks/*.parquet``, ``summary.md`` / ``summary.csv`` / ``summary.json`` (per controller and
severity: success rate, mean, IQM and p95 of every metric with 95 % bootstrap intervals of the mean
and IQM, [`hsv_env.statistics`][hsv_env.statistics]), ``worst_cases.json`` / ``worst_cases.md`` (per controller the
worst episodes: failures first, then the largest RMS error, each with its options) and
``timing.json`` (the speed of the run that flew the chunks; a resume that flies the rest records
the former runs under ``previous``, and a resume with nothing left to fly leaves it as it was).
"""

from __future__ import annotations

import functools
import io
import json
import math
import os
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core, cluster
from . import evaluation as ev
from . import statistics as st
from .entries import LEARNED, NAMES, make
from .envs import HSVCentroidEnv
from .errors import InvalidInputError
from .figures import LABELS
from .files import open_regular, read_text, regular_file, write_target, write_text
from .policies import load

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


# --------------------------------------------------------------------------- specification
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


# --------------------------------------------------------------------------- episodes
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


# --------------------------------------------------------------------------- chunks
_POLICY_LOADS: dict[tuple[str, str | None], int] = {}


@functools.lru_cache(maxsize=8)
def _policy(name: str, policy_path: str | None) -> Any:
    """The controller ``name``, built once per process (PPO: loaded once per worker); the
    `POLICY_ENTRY` is the policy at ``policy_path``, every other name the registry's."""
    _POLICY_LOADS[(name, policy_path)] = _POLICY_LOADS.get((name, policy_path), 0) + 1
    if name == POLICY_ENTRY:
        if policy_path is None:
            raise InvalidInputError(f"controllers: {POLICY_ENTRY!r} needs a policy path")
        policy = load(policy_path)
    else:
        policy = make(name)
    if name in LEARNED or name == POLICY_ENTRY:
        import torch

        torch.set_num_threads(1)
    return policy


def policy_loads() -> dict[str, int]:
    """How many times this process has built each controller (a per-process cache: 0 or 1)."""
    return {k[0]: v for k, v in _POLICY_LOADS.items()}


def _single_threaded() -> None:
    """One thread per Ray task (one CPU each): the Rust batch's rayon pool (read when the pool is
    first used) and torch (set where the PPO policy is built)."""
    os.environ.setdefault("RAYON_NUM_THREADS", "1")


def run_chunk(
    spec: CampaignSpec,
    controller: str,
    start: int,
    stop: int,
    fault: tuple[str, str] | None = None,
) -> dict[str, Any]:
    """Flies episodes start..stop-1 with ``controller``; returns per-episode rows as columns.

    ``fault = (directory, chunk name)`` is a test hook: the first attempt of that chunk writes
    its process id to ``<directory>/<chunk name>.pid`` and waits (up to 60 s) so that a test can
    kill the worker in the middle of the chunk; a retry finds the file and runs normally.
    """
    if fault is not None and fault[1] == chunk_name(controller, start, stop):
        marker = Path(fault[0]) / f"{fault[1]}.pid"
        if not marker.exists():
            tmp = marker.with_name(f".{marker.name}.tmp")
            tmp.write_text(str(os.getpid()))
            os.replace(tmp, marker)
            t_end = time.monotonic() + 60.0
            while time.monotonic() < t_end:
                time.sleep(0.05)
    t0 = time.perf_counter()
    eps = campaign_episodes(spec, start, stop)
    policy = _policy(controller, spec.policy)
    results = ev.run_batched(policy, eps, conditions_kwargs(spec.conditions), num_envs=spec.batch)
    cols: dict[str, list[Any]] = {k: [] for k in ROW_KEYS}
    for ep, r in zip(eps, results, strict=True):
        row = {
            "controller": controller, "episode": ep["episode"], "seed": ep["seed"],
            "severity": r.severity, "conditions": spec.conditions, "success": bool(r.success),
            "steps": int(r.steps), "termination_reason": r.termination_reason or "",
            "fault_kind": r.fault_kind, "fault_surface": r.fault_surface, "delay": int(r.delay),
            **{m: float(r.metrics[m]) for m in ev.METRICS},
            "options": json.dumps(ep["options"], sort_keys=True),
        }  # fmt: skip
        for k in ROW_KEYS:
            cols[k].append(row[k])
    return {
        "controller": controller, "start": start, "stop": stop, "columns": cols,
        "pid": os.getpid(), "policy_loads": policy_loads().get(controller, 0),
        "seconds": time.perf_counter() - t0,
    }  # fmt: skip


#: Columns of the per-episode result, in order.
ROW_KEYS: tuple[str, ...] = (
    "controller", "episode", "seed", "severity", "conditions", "success", "steps",
    "termination_reason", *ev.FAULT_FIELDS, *ev.METRICS, "options",
)  # fmt: skip


def _ray_task(spec_json: dict[str, Any], controller: str, start: int, stop: int,
              fault: tuple[str, str] | None) -> dict[str, Any]:  # fmt: skip
    _single_threaded()
    return run_chunk(_spec_from_json(spec_json), controller, start, stop, fault)


SPEC_KEYS = ("controllers", "episodes", "severities", "conditions", "seed", "chunk", "policy",
             "batch", "version", "env_id", "suite")  # fmt: skip


def _spec_from_json(d: Any, where: Any = "campaign.json") -> CampaignSpec:
    """The spec of a ``campaign.json`` value, checked (one-line errors naming the key)."""
    if not isinstance(d, dict):
        raise InvalidInputError(f"{where}: expected a JSON object (a campaign's specification), got "
                                f"{type(d).__name__}")  # fmt: skip
    keys = set(d)
    if keys != set(SPEC_KEYS):
        odd = sorted(keys ^ set(SPEC_KEYS))[0]
        raise InvalidInputError(f"{where}: {'unknown' if odd in keys else 'missing'} key {odd!r}")
    d = dict(d)
    for k in ("controllers", "severities"):
        if not isinstance(d[k], list) or not all(isinstance(x, str) for x in d[k]):
            raise InvalidInputError(f"{where}: {k} must be a list of names")
    d["controllers"], d["severities"] = tuple(d["controllers"]), tuple(d["severities"])
    if d["version"] != SPEC_VERSION:
        raise InvalidInputError(
            f"{where}: version {d['version']!r}, this hsv_env writes {SPEC_VERSION}"
        )
    try:
        return CampaignSpec(**d)
    except InvalidInputError as e:
        raise InvalidInputError(f"{where}: {e}") from None


def _read_manifest(path: Path) -> Any:
    try:
        return json.loads(read_text(path, "campaign.json"))
    except RecursionError:
        raise InvalidInputError(f"{path}: JSON nested too deeply; not a campaign.json this "
                                "command wrote: use another --out") from None  # fmt: skip
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise InvalidInputError(f"{path}: unreadable ({' '.join(str(e).split())}); not a "
                                "campaign.json this command wrote: use another --out") from None  # fmt: skip


def chunk_name(controller: str, start: int, stop: int) -> str:
    return f"{controller}-{start:08d}-{stop:08d}"


def _schema() -> Any:
    import pyarrow as pa

    types = {"controller": pa.string(), "episode": pa.int64(), "seed": pa.uint64(),
             "severity": pa.string(), "conditions": pa.string(), "success": pa.bool_(),
             "steps": pa.int64(), "termination_reason": pa.string(), "options": pa.string(),
             "fault_kind": pa.string(), "fault_surface": pa.string(), "delay": pa.int64()}  # fmt: skip
    return pa.schema([(k, types.get(k, pa.float64())) for k in ROW_KEYS])


#: The manifest of the chunks' digests (``chunks/digests.jsonl``): one line
#: ``{"chunk": name, "sha256": hex}`` appended after each chunk is in place; the last line of a
#: name wins. A chunk whose file does not have its recorded digest is not a result of this
#: campaign (tampered, or written by something else) and is run again.
DIGESTS = "digests.jsonl"


def _sha256(path: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    with open_regular(path, "chunk") as f:
        while block := f.read(1 << 20):
            h.update(block)
    return h.hexdigest()


def chunk_digests(out: Path) -> dict[str, str]:
    """The recorded digest of each chunk of the campaign in ``out`` (an unreadable or partial
    line, as a crash in the middle of an append leaves, is skipped)."""
    path = out / "chunks" / DIGESTS
    if not path.exists():
        return {}
    found: dict[str, str] = {}
    for line in read_text(path, DIGESTS, 256 * 1024 * 1024).splitlines():
        try:
            d = json.loads(line)
        except ValueError:
            continue
        if (
            isinstance(d, dict)
            and isinstance(d.get("chunk"), str)
            and isinstance(d.get("sha256"), str)
        ):
            found[d["chunk"]] = d["sha256"]
    return found


def _record_digest(out: Path, name: str, path: Path) -> None:
    target = write_target(out / "chunks" / DIGESTS, DIGESTS, folder=out)
    line = json.dumps({"chunk": name, "sha256": _sha256(path)}) + "\n"
    fd = os.open(target, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NONBLOCK, 0o666)
    try:
        os.write(fd, line.encode())
    finally:
        os.close(fd)


def _write_chunk(out: Path, result: dict[str, Any]) -> Path:
    """Writes a chunk's rows atomically (temporary file, then rename) and records its digest."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = (
        out
        / "chunks"
        / f"{chunk_name(result['controller'], result['start'], result['stop'])}.parquet"
    )
    table = pa.Table.from_pydict(result["columns"], schema=_schema())
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    _record_digest(out, path.name, path)
    return path


# --------------------------------------------------------------------------- driver
class _Progress:
    """Completed episodes, episodes/s and ETA (tqdm)."""

    def __init__(self, total: int, done: int, enabled: bool) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=total, initial=done, unit="ep", disable=not enabled,
                        desc="campaign", dynamic_ncols=True, smoothing=0.1)  # fmt: skip

    def update(self, n: int) -> None:
        self.bar.update(n)

    def close(self) -> None:
        self.bar.close()


def _init_ray(address: str | None, num_cpus: int | None) -> bool:
    """Connects to Ray (a local instance on the loopback interface without ``address``: see
    [`hsv_env.cluster`][hsv_env.cluster]); returns whether this call started it (and should shut it down)."""
    return cluster.init(address, num_cpus)


#: The files a campaign writes in its folder besides ``chunks/``.
OUT_FILES: tuple[str, ...] = ("campaign.json", "timing.json", "summary.md", "summary.json",
                              "summary.csv", "worst_cases.json", "worst_cases.md")  # fmt: skip


def _write(out: Path, name: str, text: str) -> None:
    """Writes ``out/name`` (never onto a FIFO or device, never through a link out of ``out``)."""
    write_text(out / name, text, name, folder=out)


def _prepare_out(spec: CampaignSpec, out: Path) -> None:
    manifest = out / "campaign.json"
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"out: {out} exists and is not a directory")
    if out.is_dir():  # every output checked before anything is written
        for name in OUT_FILES:
            write_target(out / name, name, folder=out)
    if manifest.exists():
        old = _read_manifest(manifest)
        _spec_from_json(old, manifest)
        new = spec.to_json()
        for k in new:
            if old.get(k) != new[k]:
                raise InvalidInputError(
                    f"{k}: {out} holds a campaign with {k}={old.get(k)!r}, not {new[k]!r}; "
                    "use another --out (or the same arguments to resume)"
                )
    else:
        out.mkdir(parents=True, exist_ok=True)
        _write(out, "campaign.json", json.dumps(spec.to_json(), indent=1))
    (out / "chunks").mkdir(exist_ok=True)


def chunk_problem(
    spec: CampaignSpec,
    path: Path,
    controller: str,
    start: int,
    stop: int,
    digests: Mapping[str, str] | None = None,
) -> str | None:
    """Why the chunk file ``path`` is not chunk (controller, start, stop) of ``spec`` (unreadable,
    not the digest ``digests`` records for it when given, another schema, another controller,
    episode range, seeds, conditions, severities or row count), or ``None`` if it is."""
    import pyarrow.parquet as pq

    try:
        regular_file(path, "chunk")  # a FIFO would hang pyarrow
    except InvalidInputError as e:
        return str(e)
    try:
        schema = pq.read_schema(path)
        rows = pq.read_metadata(path).num_rows
        if schema.remove_metadata() != _schema() or rows != stop - start:
            return ("not a chunk of this version (other columns or types)" if rows == stop - start
                    else f"{rows} rows, expected {stop - start}")  # fmt: skip
        d = pq.read_table(path, columns=["controller", "episode", "seed", "conditions",
                                         "severity"]).to_pydict()  # fmt: skip
    except Exception as e:  # noqa: BLE001 - any unreadable file is reported, not raised
        return f"unreadable ({type(e).__name__})"
    episodes = list(range(start, stop))
    if set(d["controller"]) != {controller}:
        return f"controller {sorted(set(d['controller']))}, expected {controller!r}"
    if d["episode"] != episodes:
        return f"episodes are not {start}..{stop - 1}"
    if d["seed"] != [spec.seed + i for i in episodes]:
        return f"seeds are not seed + episode (seed {spec.seed}): a chunk of another campaign"
    if set(d["conditions"]) != {spec.conditions}:
        return f"conditions {sorted(set(d['conditions']))}, expected {spec.conditions!r}"
    if d["severity"] != [episode_severity(spec, i) for i in episodes]:
        return "severities differ from the campaign's"
    if digests is not None and digests.get(path.name) != _sha256(path):
        # well formed and of this campaign, but not the file it wrote (e.g. results edited)
        return ("no digest recorded in the manifest" if path.name not in digests
                else "not the digest the manifest records (changed since it was written)")  # fmt: skip
    return None


def _check_chunks(spec: CampaignSpec, out: Path, say: Any = None) -> list[tuple[str, int, int]]:
    """The chunks of ``spec`` still to run: those without a file, and those whose file is not
    that chunk (moved aside to ``<name>.parquet.invalid`` and run again, with a line on stderr).
    Files in ``chunks/`` that are no chunk of this spec are ignored, and said so."""
    say = say or (lambda msg: print(f"campaign: {msg}", file=sys.stderr))
    chunks_dir = out / "chunks"
    names = {f"{chunk_name(*c)}.parquet" for c in spec.chunks()}
    stray = sorted(p.name for p in chunks_dir.glob("*.parquet") if p.name not in names)
    if stray:
        say(f"ignoring {len(stray)} file(s) in {chunks_dir} that are no chunk of this campaign: "
            f"{', '.join(stray[:5])}{' ...' if len(stray) > 5 else ''}")  # fmt: skip
    todo = []
    digests = chunk_digests(out)
    for c in spec.chunks():
        path = chunks_dir / f"{chunk_name(*c)}.parquet"
        if not path.exists():
            todo.append(c)
            continue
        why = chunk_problem(spec, path, *c, digests=digests)
        if why is not None:
            os.replace(path, path.with_name(path.name + ".invalid"))
            say(f"{path}: {why}; moved to {path.name}.invalid and run again")
            todo.append(c)
    return todo


def _policy_key(policy: str | Path) -> str:
    """A ``--policy`` as recorded: an existing path made absolute (so that a resume from another
    folder finds it), a packaged policy name as given."""
    p = Path(policy)
    return str(p.resolve()) if p.exists() else str(policy)


def run_campaign(
    controllers: Sequence[str] | str,
    episodes: int,
    severities: Sequence[str] | str = "all",
    conditions: str = "realistic",
    seed: int = 0,
    out: str | Path = "runs/campaign",
    address: str | None = None,
    chunk: int = DEFAULT_CHUNK,
    backend: str = "ray",
    batch: int = DEFAULT_BATCH,
    num_cpus: int | None = None,
    policy: str | None = None,
    progress: bool = True,
    worst: int = WORST_CASES,
    max_retries: int = MAX_RETRIES,
    max_in_flight: int | None = None,
    tables: bool = True,
    _fault: tuple[str, str] | None = None,
    env_id: str = ENV_IDS[0],
    suite: str | None = None,
) -> dict[str, Any]:
    """Runs (or resumes) a campaign; writes the chunk files and the tables into ``out``.

    ``backend``: ``"ray"`` (chunks as Ray tasks; a local Ray with ``num_cpus`` CPUs, default all,
    unless ``address`` joins a cluster: ``"auto"`` or ``"ray://host:port"``; an already
    initialised Ray is used as it is) or ``"local"`` (the same chunks in this process).
    ``max_in_flight`` bounds the chunks submitted at once (default: twice the cluster's CPUs; 1
    runs one chunk at a time, i.e. one worker). ``tables=False`` skips the summary tables.
    ``env_id``: ``HSVCentroidFaults-v0`` draws each episode's actuator fault and delay too (the
    severities in turn as given; ``all`` is the faults env's, without nominal). ``suite``: fly
    the first ``episodes`` episodes of a packaged suite (``public``, ``faults``, ...) instead of
    drawing them (its conditions; ``severities`` and ``seed`` unused). Returns
    ``{"spec", "summary", "worst_cases", "timing"}``.
    """
    names = parse_controllers(controllers)
    if policy is not None and POLICY_ENTRY not in names:
        names = (*names, POLICY_ENTRY)  # beside the registry's entries, never instead of one
    sevs = parse_severities(severities)
    if env_id == ENV_IDS[1] and sevs == tuple(ev.SEVERITIES):  # "all" of the faults env
        weights = _core.FAULTS_ENV_KWARGS["severity_weights"]
        sevs = tuple(s for s in ev.SEVERITIES if weights.get(s, 0.0) > 0.0)
    if suite is not None:
        conditions = str(ev.load_suite(suite).get("conditions", conditions))
        sevs = tuple(dict.fromkeys(e["severity"] for e in _suite_episodes(suite)))
    spec = CampaignSpec(
        names, episodes, sevs, conditions, seed,
        chunk, None if policy is None else _policy_key(policy), batch, SPEC_VERSION, env_id, suite,
    )  # fmt: skip
    if backend not in ("ray", "local"):
        raise InvalidInputError(f"backend: {backend!r} is not one of ray, local")
    if backend == "local" and address is not None:
        raise InvalidInputError("address: only with backend 'ray'")
    if isinstance(worst, bool) or not isinstance(worst, int) or worst < 0:
        raise InvalidInputError(f"worst: expected an integer >= 0, got {worst!r}")
    out = Path(out)
    _prepare_out(spec, out)
    todo = _check_chunks(spec, out)
    total = spec.episodes * len(spec.controllers)
    done = total - sum(b - a for _, a, b in todo)
    bar = _Progress(total, done, progress)
    t0 = time.perf_counter()
    info: dict[str, Any] = {"backend": backend, "chunks_run": len(todo), "workers": {},
                            "compute_s": 0.0}  # fmt: skip
    try:
        if backend == "local":
            for c in todo:
                res = run_chunk(spec, *c, fault=_fault)
                _finish(out, res, bar, info)
        else:
            _run_on_ray(spec, todo, out, bar, info, address, num_cpus, max_retries, max_in_flight,
                        _fault)  # fmt: skip
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    n_run = sum(b - a for _, a, b in todo)
    timing = {
        "backend": backend, "address": address, "chunk": spec.chunk, "chunks_run": len(todo),
        "episodes_run": n_run, "seconds": wall, "episodes_per_s": n_run / wall if wall > 0 else 0.0,
        "workers": len(info["workers"]), "policy_loads": info["workers"],
        "cluster_cpus": info.get("cluster_cpus"), "chunk_compute_s": info["compute_s"],
        "per_controller": {c: {**v, "episodes_per_s_per_worker": v["episodes"] / v["compute_s"]}
                           for c, v in info.get("by_controller", {}).items() if v["compute_s"] > 0},
    }  # fmt: skip
    previous = _previous_timing(out)
    if n_run or previous is None:  # a resume with nothing left to fly keeps the file as it was
        if previous is not None:  # the runs before this resume, oldest first
            timing["previous"] = [*previous.pop("previous", []), previous]
        _write(out, "timing.json", json.dumps(timing, indent=1))
    summary, worst_cases = report(out, worst) if tables else ([], [])
    return {"spec": spec, "summary": summary, "worst_cases": worst_cases, "timing": timing}


def _previous_timing(out: Path) -> dict[str, Any] | None:
    """The ``timing.json`` a former run of this campaign left (None if none, or unreadable)."""
    path = out / "timing.json"
    if not path.is_file():
        return None
    try:
        value = json.loads(read_text(path, "timing.json"))
    except (InvalidInputError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def _finish(out: Path, res: dict[str, Any], bar: _Progress, info: dict[str, Any]) -> None:
    _write_chunk(out, res)
    w = info["workers"].setdefault(str(res["pid"]), {})
    w[res["controller"]] = max(w.get(res["controller"], 0), res["policy_loads"])
    info["compute_s"] += res["seconds"]
    by = info.setdefault("by_controller", {}).setdefault(
        res["controller"], {"episodes": 0, "compute_s": 0.0}
    )
    by["episodes"] += res["stop"] - res["start"]
    by["compute_s"] += res["seconds"]
    bar.update(res["stop"] - res["start"])


def _run_on_ray(
    spec: CampaignSpec,
    todo: list[tuple[str, int, int]],
    out: Path,
    bar: _Progress,
    info: dict[str, Any],
    address: str | None,
    num_cpus: int | None,
    max_retries: int,
    max_in_flight: int | None,
    fault: tuple[str, str] | None,
) -> None:
    import ray

    started = _init_ray(address, num_cpus)
    try:
        cpus = int(ray.cluster_resources().get("CPU", 1))
        info["cluster_cpus"] = cpus
        task = ray.remote(num_cpus=1, max_retries=max_retries, retry_exceptions=False)(_ray_task)
        spec_json = spec.to_json()
        pending = list(todo)
        in_flight: list[Any] = []
        window = max_in_flight or max(2 * cpus, 4)  # bounded: results wait in the object store
        while pending or in_flight:
            while pending and len(in_flight) < window:
                in_flight.append(task.remote(spec_json, *pending.pop(0), fault))
            ready, in_flight = ray.wait(in_flight, num_returns=1)
            for ref in ready:
                _finish(out, ray.get(ref), bar, info)
    finally:
        if started:
            cluster.shutdown()


# --------------------------------------------------------------------------- results
def load_results(out: str | Path) -> Any:
    """Every per-episode row of a campaign directory as one pyarrow Table (sorted): the chunk
    files of its ``campaign.json`` only (files of other names in ``chunks/`` are not read)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out)
    spec = _spec_from_json(_read_manifest(out / "campaign.json"), out / "campaign.json")
    files = [
        f for c in spec.chunks() if (f := out / "chunks" / f"{chunk_name(*c)}.parquet").exists()
    ]
    if not files:
        return _schema().empty_table()
    digests = chunk_digests(out)
    for f in files:
        if digests.get(f.name) != _sha256(f):
            raise InvalidInputError(
                f"chunk: {f}: not the digest recorded in {DIGESTS}; run the campaign again "
                "(it runs that chunk again)"
            )
    t = pa.concat_tables([pq.read_table(f) for f in files])
    return t.sort_by([("controller", "ascending"), ("episode", "ascending")])


def _records(table: Any) -> list[dict[str, Any]]:
    d = table.to_pydict()
    n = table.num_rows
    return [
        {"controller": d["controller"][k], "id": d["episode"][k], "severity": d["severity"][k],
         "success": d["success"][k], "metrics": {m: d[m][k] for m in ev.METRICS}}
        for k in range(n)
    ]  # fmt: skip


def entry_labels(spec: CampaignSpec) -> dict[str, str]:
    """The table label of every entry: the registry's, and for a policy of one's own
    (``--policy``, the `POLICY_ENTRY`, flown beside the shipped ``ppo``) its path."""
    labels = dict(LABELS)
    if spec.policy is not None:
        labels[POLICY_ENTRY] = spec.policy
    return labels


def aggregate(
    table: Any, severities: Sequence[str] | None = None, labels: Mapping[str, str] | None = None
) -> list[dict[str, Any]]:
    """The bench's suite table (docs/benchmark.md §4) per controller and severity: success rate,
    mean / IQM / p95 of every metric and 95 % bootstrap intervals of the mean and IQM
    ([`hsv_env.statistics.group_table`][hsv_env.statistics.group_table]), each controller under its ``labels`` entry
    (default: the registry's labels)."""
    labels = LABELS if labels is None else labels

    sevs = list(severities) if severities is not None else list(ev.SEVERITIES)
    by_c: dict[str, list[dict[str, Any]]] = {}
    for r in _records(table):
        by_c.setdefault(r["controller"], []).append(r)
    rows: list[dict[str, Any]] = []
    for c, rs in by_c.items():
        rows += st.group_table(rs, list(ev.METRICS), sevs, controller=labels.get(c, c))
    return rows


def worst_cases(
    table: Any, k: int = WORST_CASES, metric: str = WORST_METRIC
) -> list[dict[str, Any]]:
    """Per controller the ``k`` worst episodes: failures first (fewest steps flown first), then
    the largest ``metric``; each with its options (``env.reset(options=...)`` replays it)."""
    d = table.to_pydict()
    out: list[dict[str, Any]] = []
    for c in dict.fromkeys(d["controller"]):
        idx = [j for j, cc in enumerate(d["controller"]) if cc == c]
        idx.sort(key=lambda j: (d["success"][j], d["steps"][j] if not d["success"][j] else 0,
                                -_nan_low(d[metric][j]), d["episode"][j]))  # fmt: skip
        for j in idx[:k]:
            out.append({
                "controller": c, "episode": d["episode"][j], "seed": d["seed"][j],
                "severity": d["severity"][j], "conditions": d["conditions"][j],
                "success": d["success"][j], "steps": d["steps"][j],
                "termination_reason": d["termination_reason"][j] or None,
                **{m: d[m][j] for m in dict.fromkeys(("rms", metric, *PEAKS))},
                "options": json.loads(d["options"][j]),
            })  # fmt: skip
    return out


def _nan_low(v: float) -> float:
    return -math.inf if v is None or math.isnan(v) else v


def replay(out: str | Path, controller: str, episode: int) -> ev.EpisodeResult:
    """Reflies one stored episode (from its stored options) and returns its result."""
    spec = _spec_from_json(_read_manifest(Path(out) / "campaign.json"))
    import pyarrow.compute as pc

    t = load_results(out)
    t = t.filter(pc.and_(pc.equal(t["controller"], controller), pc.equal(t["episode"], episode)))
    if t.num_rows != 1:
        raise InvalidInputError(
            f"episode: no result for controller {controller!r}, episode {episode}"
        )
    opts = json.loads(t["options"][0].as_py())
    ep = {"id": f"{episode:07d}", "severity": t["severity"][0].as_py(), "options": opts}
    return ev.run_batched(_policy(controller, spec.policy), [ep], conditions_kwargs(spec.conditions),
                          num_envs=1)[0]  # fmt: skip


def to_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Per severity: the suite table of [`hsv_env.evaluation.to_markdown`][hsv_env.evaluation.to_markdown] (the one formatter,
    [`hsv_env.statistics.markdown`][hsv_env.statistics.markdown], with `hsv_env.evaluation.SUMMARY_COLUMNS`): success
    %, ``rms_after_onset`` mean and IQM with 95 % intervals and p95, the whole-episode RMS, the
    peak q error, chattering and saturation."""

    def heading(sev: str, rs: Sequence[Mapping[str, Any]]) -> str:
        return f"**{sev}** ({rs[0]['episodes']} episodes per controller)"

    return "\n" + st.markdown(rows, ev.SUMMARY_COLUMNS, "severity", ev.SEVERITIES, heading)


def _num(v: float | None, digits: int) -> str:
    return "–" if v is None or math.isnan(v) else f"{v:.{digits}f}"


def worst_markdown(
    cases: Sequence[dict[str, Any]],
    per_controller: int = 3,
    labels: Mapping[str, str] | None = None,
) -> str:
    """The first ``per_controller`` worst cases of each controller as a table, each controller
    under its ``labels`` entry (default: the registry's labels)."""
    labels = LABELS if labels is None else labels
    extra = WORST_METRIC != "rms"
    head = "| controller | episode | severity | outcome | RMS (°/s) | "
    head += "RMS after onset (°/s) | " if extra else ""
    head += "peak p / q / r (°/s) | shift | reference | initial h, V |"
    lines = [head, "|---" * (head.count(" | ") + 1) + "|"]
    seen: dict[str, int] = {}
    for c in cases:
        if seen.get(c["controller"], 0) >= per_controller:
            continue
        seen[c["controller"]] = seen.get(c["controller"], 0) + 1
        o = c["options"]
        sh, rf, ini = o.get("shift", {}), o.get("reference", {}), o.get("initial", {})
        vec = ", ".join(f"{x:+.2f}" for x in sh.get("vector", []))
        outcome = "ok" if c["success"] else f"{c['termination_reason']} at step {c['steps']}"
        lines.append(
            f"| {labels.get(c['controller'], c['controller'])} | {c['episode']} (seed {c['seed']}) | "
            f"{c['severity']} | {outcome} | {c['rms']:.3f} | "
            + (f"{_num(c[WORST_METRIC], 3)} | " if extra else "")
            + " / ".join(_num(c[m], 2) for m in PEAKS)
            + " | "
            f"{sh.get('profile', 'none')} ({vec}) m, t0 {sh.get('onset', 0):.2f} s | {rf.get('kind', '')} | "
            f"{ini.get('altitude', float('nan')) / 1000:.1f} km, {ini.get('velocity', float('nan')):.0f} m/s |"
        )
    return "\n".join(lines) + "\n"


def report(
    out: str | Path, worst: int = WORST_CASES
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Writes summary.{md,csv,json} and worst_cases.{json,md} from the chunk files."""
    import csv

    out = Path(out)
    spec = _spec_from_json(_read_manifest(out / "campaign.json"))
    table = load_results(out)
    labels = entry_labels(spec)
    rows = aggregate(table, spec.severities, labels)
    cases = worst_cases(table, worst)
    md = to_markdown(rows)
    for name in OUT_FILES[2:]:  # all checked before any is written
        write_target(out / name, name, folder=out)
    _write(out, "summary.md", md)
    _write(out, "summary.json", json.dumps(rows, indent=1))
    if rows:
        f = io.StringIO(newline="")
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
        _write(out, "summary.csv", f.getvalue())
    _write(out, "worst_cases.json", json.dumps(cases, indent=1))
    _write(out, "worst_cases.md", worst_markdown(cases, labels=labels))
    return rows, cases


# --------------------------------------------------------------------------- throughput
def throughput(
    episodes: int = 1024,
    chunks: Sequence[int] = (64, 256, 1024),
    workers: Sequence[int] = (1, 2),
    repeats: int = 5,
    controller: str = "tsmc",
    severity: str = "moderate",
    conditions: str = "realistic",
    out: str | Path = "campaign_throughput",
) -> dict[str, Any]:
    """Episodes/s of the in-process batched sweep ([`hsv_env.evaluation.run_batched`][hsv_env.evaluation.run_batched] on the
    pre-drawn episodes, rayon on every core) against campaigns on a local Ray with
    ``max(workers)`` CPUs, at 1 and 2 chunks in flight (= 1 and 2 busy workers, one thread each),
    per chunk size. The runs are interleaved (every repeat runs every configuration), medians of
    ``repeats``.

    Overhead per chunk = (workers · wall time − Σ chunk compute time) / chunks: what a chunk
    costs beyond flying its episodes (scheduling, drawing the scenarios is inside the compute
    time, serialising the rows, the Parquet write and the driver's bookkeeping).
    """
    import shutil
    import tempfile

    spec = CampaignSpec(
        (controller,), episodes, (severity,), conditions, 0, episodes, batch=episodes
    )
    eps = campaign_episodes(spec, 0, episodes)
    pol = _policy(controller, None)
    kw = conditions_kwargs(conditions)
    Path(out).mkdir(parents=True, exist_ok=True)

    def sweep() -> float:
        t0 = time.perf_counter()
        ev.run_batched(pol, eps, kw, num_envs=DEFAULT_BATCH)
        return time.perf_counter() - t0

    def campaign(chunk: int, w: int) -> dict[str, Any]:
        d = Path(tempfile.mkdtemp(dir=out))
        try:
            return run_campaign(controller, episodes, severity, conditions, 0, d, chunk=chunk,
                                backend="ray", batch=min(DEFAULT_BATCH, chunk), progress=False, max_in_flight=w,
                                tables=False)["timing"]  # fmt: skip
        finally:
            shutil.rmtree(d, ignore_errors=True)

    times: dict[tuple[Any, ...], list[dict[str, float]]] = {}
    cluster.start_local(max(workers))
    try:
        sweep()
        campaign(max(chunks), max(workers))  # warm-up: starts the workers and their imports
        for _ in range(repeats):
            times.setdefault(("sweep",), []).append({"seconds": sweep()})
            for c in chunks:
                for w in workers:
                    t = campaign(c, w)
                    times.setdefault(("ray", w, c), []).append(
                        {"seconds": t["seconds"], "compute": t["chunk_compute_s"],
                         "chunks": t["chunks_run"]})  # fmt: skip
    finally:
        cluster.shutdown()
    load = os.getloadavg()
    res: dict[str, Any] = {"episodes": episodes, "controller": controller, "severity": severity,
                           "conditions": conditions, "repeats": repeats, "cpu": ev.cpu_model(),
                           "load_average_1_5_15": load, "runs": []}  # fmt: skip
    for key, ts in times.items():
        med = float(np.median([t["seconds"] for t in ts]))
        row: dict[str, Any] = {"kind": "in-process batched sweep" if key[0] == "sweep" else "ray campaign",
                               "workers": None if key[0] == "sweep" else key[1],
                               "chunk": None if key[0] == "sweep" else key[2],
                               "seconds_median": med, "episodes_per_s": episodes / med,
                               "seconds_all": [t["seconds"] for t in ts]}  # fmt: skip
        if key[0] == "ray":
            w = key[1]
            row["episodes_per_s_per_worker"] = episodes / med / w
            row["overhead_per_chunk_s"] = float(np.median(
                [(w * t["seconds"] - t["compute"]) / t["chunks"] for t in ts]))  # fmt: skip
            row["compute_s_all"] = [t["compute"] for t in ts]
        res["runs"].append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)
    _write(Path(out), "throughput.json", json.dumps(res, indent=1))
    return res
