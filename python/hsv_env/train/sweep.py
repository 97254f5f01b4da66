"""Training sweeps on Ray Tune: every (configuration, seed) of a grid is one trial of ``run()``.

    python -m hsv_env.train.tune --config train/configs/ppo.yaml --seeds 3 \\
        --grid '{"ppo.learning_rate": [3e-4, 1e-4], "ppo.n_epochs": [5, 10]}' [--address auto]

The grid's keys are dotted paths into the training config (``ppo.learning_rate`` is
``cfg["ppo"]["learning_rate"]``); the sweep is their Cartesian product, each configuration trained
with ``--seeds`` seeds (the config's seed + 0, 1, ...). ``--set`` fixes further keys the same way
(for instance ``'{"num_envs": 8}'``).

Each trial is [`hsv_env.train.ppo.run`][hsv_env.train.ppo.run] with one CPU (``tune.with_resources``) and one torch
thread, writing its run directory and ``metadata.json`` exactly as ``python -m hsv_env.train`` does, to
``<out>/trials/c<k>/seed<s>``. It is scored with the training script's validation metric: the
score of its kept (best) model, 100 · success rate − mean RMS error (°/s) on the validation
episodes (``metadata.json`` ``best``; the error is ``rms_after_onset`` where the run reports it).
The sweep writes ``<out>/summary.md`` / ``summary.csv`` / ``summary.json`` (one row per
configuration, its seeds pooled: mean, standard deviation, minimum and maximum of the score, mean
success and error, sorted by the mean score, best first) and ``<out>/trials.csv`` (one row per
trial). Tune's own records go to ``<out>/ray_results``. A configuration whose kept model is the
untrained one (``best_timesteps = 0``: no validation after the start beat it) is marked so in the
summary: training did not improve on the starting policy (for a residual, on its base).

Without ``--address`` a local Ray with ``--cpus`` CPUs (default all) runs the trials; with
``--address auto`` or ``ray://host:port`` they run on a cluster (every node needs hsv_env installed,
the same version: the trials import `hsv_env.train`).
"""

from __future__ import annotations

import copy
import csv
import itertools
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import cluster
from ..tuning import tuning  # train_ppo.run tunes inside one too; `trial` says so explicitly
from . import ppo as train_ppo
from .ppo import DEFAULT_CONFIG, load_config


# --------------------------------------------------------------------------- configurations
def set_dotted(cfg: dict[str, Any], key: str, value: Any) -> None:
    """``cfg["a"]["b"] = value`` for ``key = "a.b"``; the path must exist up to its last part."""
    if not isinstance(key, str) or not key or any(not p for p in key.split(".")):
        raise ValueError(f"grid: invalid key {key!r} (a dotted path such as 'ppo.learning_rate')")
    parts = key.split(".")
    node = cfg
    for i, p in enumerate(parts[:-1]):
        if p not in node:
            node[p] = {}
        if not isinstance(node[p], dict):
            raise ValueError(
                f"grid: {key!r}: {'.'.join(parts[: i + 1])} is not a section of the config"
            )
        node = node[p]
    node[parts[-1]] = value


def apply_overrides(cfg: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """A deep copy of ``cfg`` with the dotted-key overrides applied."""
    out = copy.deepcopy(dict(cfg))
    for k, v in overrides.items():
        set_dotted(out, k, v)
    return out


def parse_grid(grid: str | Mapping[str, Any] | None) -> dict[str, list[Any]]:
    """A JSON object (or dict) of dotted key -> non-empty list of values."""
    if grid is None:
        return {}
    if isinstance(grid, str):
        try:
            grid = json.loads(grid)
        except json.JSONDecodeError as e:
            raise ValueError(f"grid: not valid JSON ({e})") from None
    if not isinstance(grid, Mapping):
        raise ValueError('grid: expected a JSON object {"section.key": [values, ...]}')
    out: dict[str, list[Any]] = {}
    for k, v in grid.items():
        if not isinstance(v, list) or not v:
            raise ValueError(f"grid: {k!r} must map to a non-empty list of values, got {v!r}")
        set_dotted({}, k, None)  # checks the key's form
        out[k] = list(v)
    return out


def combinations(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """The Cartesian product of the grid, in order (the last key varies fastest)."""
    keys = list(grid)
    return [
        dict(zip(keys, vals, strict=True)) for vals in itertools.product(*(grid[k] for k in keys))
    ]


def validation_score(best: Mapping[str, Any]) -> float:
    """The training script's model-selection score: 100 · success − mean error (°/s)."""
    err = best.get("score_rms", best.get("rms_mean"))
    if err is None or "success_rate" not in best:
        raise ValueError("metadata: the run has no validation result ('best' is empty)")
    return 100.0 * float(best["success_rate"]) - float(err)


# --------------------------------------------------------------------------- the trial
def trial(
    config: dict[str, Any],
    base: dict[str, Any],
    combos: list[dict[str, Any]],
    out: str,
    timesteps: int | None,
    eval_freq: int | None,
) -> dict[str, Any]:
    """One Tune trial: trains configuration ``config["combo"]`` with seed ``config["seed"]``."""
    os.environ.setdefault("RAYON_NUM_THREADS", "1")  # one CPU: the Rust batch runs inline
    import torch

    torch.set_num_threads(1)

    k, seed = int(config["combo"]), int(config["seed"])
    cfg = apply_overrides(base, combos[k])
    cfg["torch_threads"] = 1
    run_dir = Path(out) / "trials" / f"c{k:02d}" / f"seed{seed}"
    with tuning("python -m hsv_env.train.tune"):
        meta = train_ppo.run(cfg, run_dir, total_timesteps=timesteps, seed=seed, progress_bar=False,
                             eval_freq=eval_freq)  # fmt: skip
    best = meta["best"]
    result = {
        "score": validation_score(best),
        "success_rate": float(best["success_rate"]),
        "rms": float(best.get("score_rms", best["rms_mean"])),
        "best_timesteps": int(best.get("timesteps", meta["timesteps"])),
        "timesteps": int(meta["timesteps"]), "wall_time_s": float(meta["wall_time_s"]),
        "env_steps_per_s": float(meta["env_steps_per_s"]), "combo": k, "seed": seed,
        "run_dir": str(run_dir),
    }  # fmt: skip
    from ray import tune

    tune.report(result)
    return result


# --------------------------------------------------------------------------- the sweep
def sweep(
    config: str | Path | Mapping[str, Any] = DEFAULT_CONFIG,
    grid: str | Mapping[str, Any] | None = None,
    seeds: int = 3,
    out: str | Path = "runs/tune",
    address: str | None = None,
    num_cpus: int | None = None,
    timesteps: int | None = None,
    eval_freq: int | None = None,
    fixed: str | Mapping[str, Any] | None = None,
    name: str = "sweep",
) -> dict[str, Any]:
    """Runs the sweep on Ray Tune; returns ``{"trials": [...], "summary": [...]}``."""
    from ray import tune

    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"seeds: expected an integer >= 1, got {seeds!r}")
    g = parse_grid(grid)
    fixed_map = json.loads(fixed) if isinstance(fixed, str) else dict(fixed or {})
    if not isinstance(fixed_map, dict):
        raise ValueError('set: expected a JSON object {"section.key": value}')
    base = load_config(config) if not isinstance(config, Mapping) else copy.deepcopy(dict(config))
    base = apply_overrides(base, fixed_map)
    combos = combinations(g) if g else [{}]
    seed_list = [int(base.get("seed", 0)) + s for s in range(seeds)]
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)

    if address is None:
        started = cluster.init(None, num_cpus)  # local: the loopback interface only
    else:
        started = cluster.init(address)  # every node has hsv_env installed: trials import it
    try:
        fn = tune.with_parameters(trial, base=base, combos=combos, out=str(out),
                                  timesteps=timesteps, eval_freq=eval_freq)  # fmt: skip
        tuner = tune.Tuner(
            tune.with_resources(fn, {"cpu": 1}),
            param_space={
                "combo": tune.grid_search(list(range(len(combos)))),
                "seed": tune.grid_search(seed_list),
            },  # fmt: skip
            tune_config=tune.TuneConfig(metric="score", mode="max", reuse_actors=True),
            run_config=tune.RunConfig(name=name, storage_path=str(out / "ray_results"), verbose=0),
        )
        grid_result = tuner.fit()
    finally:
        if started:
            cluster.shutdown()
    trials = []
    for r in list(grid_result):  # type: ignore[call-overload]  # ResultGrid is iterable at run time
        if r.error is not None:
            raise RuntimeError(f"trial {r.config} failed: {r.error}")
        m = r.metrics
        trials.append({**{k: m[k] for k in ("combo", "seed", "score", "success_rate", "rms",
                                            "best_timesteps", "timesteps", "wall_time_s",
                                            "env_steps_per_s", "run_dir")},
                       "overrides": combos[int(m["combo"])]})  # fmt: skip
    trials.sort(key=lambda t: (t["combo"], t["seed"]))
    summary = summarize(trials, combos)
    write_tables(out, trials, summary, g)
    return {"trials": trials, "summary": summary, "out": str(out)}


def summarize(
    trials: Sequence[Mapping[str, Any]], combos: Sequence[Mapping[str, Any]]
) -> list[dict[str, Any]]:
    """One row per configuration with its seeds pooled, sorted by mean score (best first)."""
    rows: list[dict[str, Any]] = []
    for k, combo in enumerate(combos):
        ts = [t for t in trials if t["combo"] == k]
        if not ts:
            continue
        s = np.array([t["score"] for t in ts], dtype=np.float64)
        rows.append({
            "config": f"c{k:02d}", "overrides": dict(combo), "seeds": len(ts),
            "score_mean": float(s.mean()), "score_std": float(s.std(ddof=1)) if len(s) > 1 else math.nan,
            "score_min": float(s.min()), "score_max": float(s.max()),
            "success_rate_mean": float(np.mean([t["success_rate"] for t in ts])),
            "rms_mean": float(np.mean([t["rms"] for t in ts])),
            "scores": [float(x) for x in s], "run_dirs": [t["run_dir"] for t in ts],
            # seeds whose kept model is the untrained one: no validation beat the start
            "untrained_kept": sum(int(t["best_timesteps"]) == 0 for t in ts),
        })  # fmt: skip
    rows.sort(key=lambda r: -float(r["score_mean"]))
    return rows


def write_tables(out: Path, trials: Sequence[Mapping[str, Any]], summary: Sequence[Mapping[str, Any]],
                 grid: Mapping[str, Any]) -> None:  # fmt: skip
    (out / "summary.json").write_text(json.dumps(list(summary), indent=1))
    keys = list(grid)
    with (out / "summary.csv").open("w", newline="") as f:
        cols = ["rank", "config", *keys, "seeds", "score_mean", "score_std", "score_min", "score_max",
                "success_rate_mean", "rms_mean", "untrained_kept"]  # fmt: skip
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for i, r in enumerate(summary, 1):
            w.writerow({"rank": i, **{c: r[c] for c in cols if c in r}, **r["overrides"]})
    with (out / "trials.csv").open("w", newline="") as f:
        cols = ["config", *keys, "seed", "score", "success_rate", "rms", "best_timesteps", "timesteps",
                "wall_time_s", "env_steps_per_s", "run_dir"]  # fmt: skip
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for t in trials:
            w.writerow({"config": f"c{t['combo']:02d}", **t["overrides"],
                        **{c: t[c] for c in cols if c in t}})  # fmt: skip
    lines = ["| rank | config | " + " | ".join(keys) + (" | " if keys else "")
             + "seeds | score mean ± sd (min, max) | success % | error (°/s) | kept model |",
             "|---" * (7 + len(keys)) + "|"]  # fmt: skip
    for i, r in enumerate(summary, 1):
        vals = " | ".join(str(r["overrides"][k]) for k in keys) + (" | " if keys else "")
        sd = "" if math.isnan(r["score_std"]) else f" ± {r['score_std']:.3f}"
        lines.append(f"| {i} | {r['config']} | {vals}{r['seeds']} | {r['score_mean']:.3f}{sd} "
                     f"({r['score_min']:.3f}, {r['score_max']:.3f}) | "
                     f"{100 * r['success_rate_mean']:.1f} | {r['rms_mean']:.4f} | "
                     f"{kept_model(r['untrained_kept'], r['seeds'])} |")  # fmt: skip
    untrained = [r["config"] for r in summary if r["untrained_kept"]]
    if untrained:
        lines += ["", f"Untrained: the kept model of {', '.join(untrained)} is the untrained one in some "
                  "seeds (best_timesteps = 0): training did not improve on the starting policy there."]  # fmt: skip
    (out / "summary.md").write_text("\n".join(lines) + "\n")


def kept_model(untrained: int, seeds: int) -> str:
    """The kept-model cell of a configuration: trained, or untrained in how many seeds."""
    if untrained == 0:
        return "trained"
    if untrained == seeds:
        return "**untrained** (best_timesteps = 0)"
    return f"**untrained in {untrained} of {seeds} seeds** (best_timesteps = 0)"
