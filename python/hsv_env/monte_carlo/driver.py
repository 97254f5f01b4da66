"""The driver of a campaign: plans the chunks that are missing, flies them locally or on Ray,
writes each as it finishes, and the summary at the end. Part of [`hsv_env.monte_carlo`][hsv_env.monte_carlo]."""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import _core, cluster
from .. import evaluation as ev
from ..errors import InvalidInputError
from ..files import read_text, regular_file, write_target
from .chunks import _ray_task, run_chunk
from .results import report
from .spec import (
    DEFAULT_BATCH,
    DEFAULT_CHUNK,
    ENV_IDS,
    MAX_RETRIES,
    POLICY_ENTRY,
    SPEC_VERSION,
    WORST_CASES,
    CampaignSpec,
    _suite_episodes,
    episode_severity,
    parse_controllers,
    parse_severities,
)
from .store import (
    OUT_FILES,
    _read_manifest,
    _schema,
    _sha256,
    _spec_from_json,
    _write,
    _write_chunk,
    chunk_digests,
    chunk_name,
)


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


def _campaign_spec(
    controllers: Sequence[str] | str,
    episodes: int,
    severities: Sequence[str] | str,
    conditions: str,
    seed: int,
    chunk: int,
    batch: int,
    policy: str | None,
    env_id: str,
    suite: str | None,
) -> CampaignSpec:
    """The checked specification of `run_campaign`'s arguments (the faults env's ``all``
    without nominal; a suite's conditions and severities)."""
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
    return spec


def _record_timing(out: Path, spec: CampaignSpec, backend: str, address: str | None,
                   todo: list[tuple[str, int, int]], info: dict[str, Any], wall: float) -> dict[str, Any]:  # fmt: skip
    """The speed of this run, written to ``timing.json`` (former runs under ``previous``; a
    resume with nothing left to fly keeps the file as it was)."""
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
    return timing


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
    spec = _campaign_spec(controllers, episodes, severities, conditions, seed, chunk, batch,
                          policy, env_id, suite)  # fmt: skip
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
    timing = _record_timing(out, spec, backend, address, todo, info, time.perf_counter() - t0)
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
