"""The campaign's throughput measurement (episodes per second by chunk size). Part of [`hsv_env.monte_carlo`][hsv_env.monte_carlo]."""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import cluster
from .. import evaluation as ev
from .chunks import _policy
from .driver import run_campaign
from .spec import DEFAULT_BATCH, CampaignSpec, campaign_episodes, conditions_kwargs
from .store import _write


def _throughput_rows(times: dict[tuple[Any, ...], list[dict[str, float]]], episodes: int) -> list[dict[str, Any]]:  # fmt: skip
    """One row per configuration: the median time and rate (per worker and the overhead per
    chunk on Ray), printed as it is made."""
    rows: list[dict[str, Any]] = []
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
        rows.append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)
    return rows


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
    res["runs"] = _throughput_rows(times, episodes)
    _write(Path(out), "throughput.json", json.dumps(res, indent=1))
    return res
