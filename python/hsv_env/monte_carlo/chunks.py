"""A chunk of a campaign: consecutive episodes of one controller flown by the batched
evaluator, one row per episode; the per-process policy cache; the Ray task. Part of [`hsv_env.monte_carlo`][hsv_env.monte_carlo]."""

from __future__ import annotations

import functools
import json
import os
import time
from pathlib import Path
from typing import Any

from .. import evaluation as ev
from ..entries import LEARNED, make
from ..errors import InvalidInputError
from ..policies import load
from .spec import POLICY_ENTRY, CampaignSpec, campaign_episodes, conditions_kwargs
from .store import ROW_KEYS, _spec_from_json, chunk_name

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


def _ray_task(spec_json: dict[str, Any], controller: str, start: int, stop: int,
              fault: tuple[str, str] | None) -> dict[str, Any]:  # fmt: skip
    _single_threaded()
    return run_chunk(_spec_from_json(spec_json), controller, start, stop, fault)
