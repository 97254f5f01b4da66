"""Speed and memory of HSVCentroid-v0 (docs/benchmark.md §5): ``python -m hsv_env.perf``.

- single env through ``gym.make`` (default wrappers) against ``Pendulum-v1`` through
  ``gym.make``, both stepping a fixed precomputed action array, as a ratio (≥ 1 means faster);
- the native vector env at 1, 8, 64 and 256 sub-envs, in env-steps/s;
- Gymnasium's own numpy ``CartPoleVectorEnv`` at 64 sub-envs, as a vectorised reference anchor
  (the ratio of our vector env at 64 to it);
- the same at 64 sub-envs with ``info="minimal"`` (what trainers read);
- the RSS added by a 256-sub-env vector env;
- the speed-up from one to all of the batch pool's threads at 64 and 256 sub-envs (the one-thread
  figures come from a child process with ``HSV_ENV_THREADS=1``);
- with ``--sweeps``, sliding-mode sweeps of the public suite in episodes/s.
Each figure with a target is printed against it (``TARGETS``). The CPU model, the SIMD path of the lane kernel (``hsv_env._core.SIMD_PATH``) and the load average before and after are printed with
the figures. Each figure is the median of ``--repeats`` runs, measured in this process on this machine.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from .. import _core, controllers, policies
from .. import evaluation as ev
from ..envs import HSVCentroidEnv
from ..evaluation import cpu_model
from ..policies import PACKAGED
from ..suites import TUNING_SEED_MIN
from ._common import (
    ArgumentParser,
    HelpFormatter,
    Outputs,
    UsageError,
    bounded,
    marked_files,
    paste,
    run,
    writable_file,
)


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def _median_rate(fn: Callable[[], float], repeats: int) -> float:
    return statistics.median(fn() for _ in range(repeats))


def single_env_rate(env_id: str, steps: int, **kwargs) -> float:
    """Steps/s of ``gym.make(env_id)`` with a fixed precomputed action array (resets included)."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    space = env.action_space
    if not isinstance(space, gym.spaces.Box):
        raise TypeError(f"{env_id}: the rate benchmark needs a Box action space, got {space}")
    actions = rng.uniform(space.low, space.high, size=(steps, *space.shape)).astype(np.float32)
    if env_id.startswith("HSVCentroid"):
        actions *= 0.05  # small actions: long episodes, as a controller flies them
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    dt = time.perf_counter() - t0
    env.close()
    return steps / dt


def _vector_rate(env: Any, actions: np.ndarray, num_envs: int, steps: int) -> float:
    """Env-steps/s of a vector env stepped with a cycle of 16 precomputed action batches."""
    env.reset(seed=0)
    n = max(steps // num_envs, 20)
    t0 = time.perf_counter()
    for k in range(n):
        env.step(actions[k % 16])
    dt = time.perf_counter() - t0
    env.close()
    return n * num_envs / dt


def vector_env_rate(num_envs: int, steps: int, info: str = "full") -> float:
    """Env-steps/s of the native vector env (``info`` level ``full``, the default, or ``minimal``)."""
    rng = np.random.default_rng(0)
    actions = (0.05 * rng.uniform(-1, 1, size=(16, num_envs, 3))).astype(np.float32)
    env = gym.make_vec("HSVCentroid-v0", num_envs=num_envs, info=info)
    return _vector_rate(env, actions, num_envs, steps)


#: Sub-envs of the vectorised-anchor comparison (ours and CartPoleVectorEnv) and of the
#: throughput, thread-speed-up and memory figures (docs/benchmark.md §5).
ANCHOR_SUB_ENVS = 64
TARGET_SUB_ENVS = 256

#: The speed targets of docs/benchmark.md §5 that ``perf`` checks its figures against.
TARGETS: dict[str, float] = {
    "single_over_pendulum": 2.0,  # single env via gym.make / Pendulum-v1
    "vector_64_over_cartpole_64": 1.2,  # vector env x64 / CartPoleVectorEnv x64 (stretch target)
    "vector_256_steps_per_s": 3e6,  # env-steps/s on 2 cores
    "speedup_256_one_to_two_threads": 1.8,
}
#: The planners' target (docs/benchmark.md §5): CPU time per control step on one core (ms).
PLANNER_TARGET_MS = 2.0
#: The episodes the planners' cost is measured on: tuning-split seeds (never a shipped suite's),
#: a severe shift without a fault, and a stuck elevon (the oracle's long horizon) with a delay.
PLANNER_EPISODES: dict[str, dict[str, Any]] = {
    "severe shift": {"severity": "severe"},
    "stuck elevon, 20 ms delay": {
        "severity": "severe", "delay": 2,
        "fault": {"kind": "stuck", "surface": "right_elevon", "onset": 1.0, "offset": 2.0},
    },
}  # fmt: skip


def planner_ms_per_step(name: str, options: dict[str, Any], steps: int, seed: int) -> float:
    """CPU time (ms, one thread) per control step of the planner entry ``name`` (``oracle`` or
    ``mpc``) over ``steps`` steps of the episode ``options`` drawn with ``seed``."""
    env = HSVCentroidEnv()
    obs, _ = env.reset(seed=seed, options=options)
    policy = controllers.make(name)
    policy = policy.for_env(env) if hasattr(policy, "for_env") else policy
    t0 = time.process_time()
    for _ in range(steps):
        obs, _, term, trunc, _ = env.step(policy(obs))
        if term or trunc:
            obs, _ = env.reset(seed=seed, options=options)
            policy.reset()
    return (time.process_time() - t0) / steps * 1e3


def planner_costs(steps: int, repeats: int) -> dict[str, dict[str, float]]:
    """Median CPU ms per control step of ``oracle`` and ``mpc`` on [`PLANNER_EPISODES`][hsv_env.cli.perf.PLANNER_EPISODES]."""
    os.environ.setdefault("RAYON_NUM_THREADS", "1")
    out: dict[str, dict[str, float]] = {}
    for name in ("oracle", "mpc"):
        out[name] = {
            label: float(np.median([planner_ms_per_step(name, opts, steps, TUNING_SEED_MIN + 7)
                                    for _ in range(repeats)]))
            for label, opts in PLANNER_EPISODES.items()
        }  # fmt: skip
    return out


def _verdict(value: float, target: float) -> str:
    shown = f"{target / 1e6:g} M" if target >= 1e6 else f"{target:g}"
    return f"≥ {shown}: {'met' if value >= target else 'missed'}"


def _load_average() -> float:
    """The 1-minute load average (NaN where the platform has none)."""
    try:
        return os.getloadavg()[0]
    except (AttributeError, OSError):
        return float("nan")


def cartpole_vector_rate(num_envs: int, steps: int) -> float:
    """Env-steps/s of Gymnasium's numpy ``CartPoleVectorEnv`` (random actions, autoreset)."""
    env = gym.make_vec("CartPole-v1", num_envs=num_envs, vectorization_mode="vector_entry_point")
    actions = np.random.default_rng(0).integers(0, 2, size=(16, num_envs))
    return _vector_rate(env, actions, num_envs, steps)


def one_thread_rates(sizes: list[int], steps: int, repeats: int) -> dict[int, float]:
    """The vector-env figures of ``sizes`` in a child process whose batch pool has one thread."""
    import subprocess

    code = (
        "import json, hsv_env.cli.perf as p; "
        f"print(json.dumps({{n: p._median_rate(lambda n=n: p.vector_env_rate(n, {steps}), {repeats}) "
        f"for n in {list(sizes)!r}}}))"
    )
    env = {**os.environ, "HSV_ENV_THREADS": "1"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True
    )
    return {int(k): float(v) for k, v in json.loads(out.stdout.strip().splitlines()[-1]).items()}


def vector_env_rss_mb(num_envs: int = TARGET_SUB_ENVS) -> float:
    before = _rss_mb()
    env = gym.make_vec("HSVCentroid-v0", num_envs=num_envs)
    env.reset(seed=0)
    a = np.zeros((num_envs, 3), np.float32)
    for _ in range(50):
        env.step(a)
    after = _rss_mb()
    env.close()
    return after - before


def sweep_rates(repeats: int) -> dict[str, dict[str, float]]:
    """Episodes/s of the public suite for each sliding-mode controller, one by one and batched."""
    suite = ev.load_suite("public")
    out: dict[str, dict[str, float]] = {}
    for name in controllers.NAMES:
        rates = {}
        for mode, batched in (("single", False), ("batched", True)):

            def once(batched: bool = batched, name: str = name) -> float:
                t0 = time.perf_counter()
                res = ev.run_suite(controllers.make(name), suite, batched=batched)
                return len(res) / (time.perf_counter() - t0)

            rates[mode] = _median_rate(once, repeats)
        out[name] = rates
    return out


#: Most env steps of one timed run (--single-steps, --vector-steps): minutes, not days.
MAX_STEPS_PER_RUN = 10**9


#: The figure columns of the speed table (``perf`` prints it; ``--update-readme`` pastes it).
TABLE_HEADER = ("| measurement | value | target (docs/benchmark.md §5) |", "|---|---|---|")


#: the batch sizes of the policy-network figures (one observation, a large vector env's batch)
POLICY_BATCHES = (1, 256)


def policy_net_times(name: str, repeats: int, calls: int = 200) -> dict[int, dict[str, float]]:
    """µs per ``predict`` call of packaged policy ``name``: its network in the crate's arithmetic
    (``"rust"``) and SB3's torch network on the same weights (``"torch"``, one torch thread),
    for every batch size of [`POLICY_BATCHES`][hsv_env.cli.perf.POLICY_BATCHES]; the median of ``repeats`` runs of ``calls``
    calls, on fixed normal inputs."""
    import torch

    torch.set_num_threads(1)
    rust, ref = policies.load(name).model, policies.load(name, reference=True).model
    d = rust.spec["obs_dim"]
    out: dict[int, dict[str, float]] = {}
    for n in POLICY_BATCHES:
        x = np.random.default_rng(n).normal(0.0, 1.0, (n, d)).astype(np.float32)
        row: dict[str, float] = {}
        for label, model in (("rust", rust), ("torch", ref)):
            model.predict(x, deterministic=True)  # warm up
            runs = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                for _ in range(calls):
                    model.predict(x, deterministic=True)
                runs.append((time.perf_counter() - t0) / calls * 1e6)
            row[label] = float(np.median(runs))
        out[n] = row
    return out


def table_lines(res: dict[str, Any]) -> list[str]:
    """The speed table of one ``perf`` run (``res``: the figures of [`_main`][hsv_env.cli.perf._main]'s JSON), each
    figure with a target beside its verdict."""
    t = res["targets"]
    ours, pend = res["single_env_steps_per_s"], res["pendulum_steps_per_s"]
    vec, one = res["vector_env_steps_per_s"], res["vector_env_one_thread_steps_per_s"]
    cartpole, minimal = (
        res["cartpole_vector_64_steps_per_s"],
        res["vector_64_minimal_info_steps_per_s"],
    )
    anchor_n = ANCHOR_SUB_ENVS
    rows = [
        *TABLE_HEADER,
        f"| HSVCentroid-v0 via gym.make | {ours:,.0f} steps/s | |",
        f"| Pendulum-v1 via gym.make | {pend:,.0f} steps/s | |",
        f"| ratio HSVCentroid / Pendulum | {ours / pend:.2f} | "
        f"{_verdict(ours / pend, t['single_over_pendulum'])} |",
    ]
    for n, v in vec.items():
        goal = _verdict(v, t["vector_256_steps_per_s"]) if int(n) == TARGET_SUB_ENVS else ""
        rows.append(f"| vector env, {n} sub-envs | {v:,.0f} env-steps/s | {goal} |")
    rows.append(
        f"| gymnasium CartPoleVectorEnv (numpy), {anchor_n} sub-envs | {cartpole:,.0f} env-steps/s | |"
    )
    if anchor_n in vec:
        rows.append(
            f"| ratio HSVCentroid vector / CartPoleVectorEnv at {anchor_n} | "
            f"{vec[anchor_n] / cartpole:.2f} | "
            f"{_verdict(vec[anchor_n] / cartpole, t['vector_64_over_cartpole_64'])} (stretch target) |"
        )
    rows.append(
        f"| vector env, {anchor_n} sub-envs, info='minimal' | {minimal:,.0f} env-steps/s, "
        f"{minimal / cartpole:.2f} × CartPoleVectorEnv | "
        f"{_verdict(minimal / cartpole, t['vector_64_over_cartpole_64'])} |"
    )
    rows.append(
        f"| RSS added by a {TARGET_SUB_ENVS}-sub-env vector env | {res['vector_256_rss_mb']:.1f} MB | |"
    )
    for n, v in one.items():
        goal = (
            _verdict(vec[n] / v, t["speedup_256_one_to_two_threads"])
            if int(n) == TARGET_SUB_ENVS
            else ""
        )
        rows.append(
            f"| vector env, {n} sub-envs, 1 thread / {res['batch_threads']} threads | {v:,.0f} / "
            f"{vec[n]:,.0f} env-steps/s (speed-up {vec[n] / v:.2f}) | {goal} |"
        )
    for name, costs in res.get("planner_ms_per_step", {}).items():
        for label, ms in costs.items():
            rows.append(
                f"| {name}, CPU per control step on one core ({label}) | {ms:.2f} ms | "
                f"≤ {PLANNER_TARGET_MS:g} ms: {'met' if ms <= PLANNER_TARGET_MS else 'missed'} |"
            )
    for name, r in res.get("sweeps_episodes_per_s", {}).items():
        rows.append(
            f"| {name} sweep of the public suite | {r['single']:.1f} episodes/s single, "
            f"{r['batched']:.1f} batched | |"
        )
    return rows


def readme_block(res: dict[str, Any], table: list[str]) -> str:
    """The ``perf`` block of a Markdown file: the command, the machine and the table (no date:
    the machine and the load are what a figure depends on)."""
    load = res["load_average"]
    return "\n".join([
        f"`python -m hsv_env.perf --repeats {res['repeats']}` on {res['cpu']} "
        f"({res['machine']}; lane kernel {res['simd_path']}, {res['simd_lanes']} lanes; "
        f"load average {load[0]:.2f} before, {load[1]:.2f} after):",
        "",
        *table,
    ])  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.perf", _main, argv)


def _parser() -> ArgumentParser:
    p = ArgumentParser(
        prog="python -m hsv_env.perf", description=__doc__.splitlines()[0],
        formatter_class=HelpFormatter,
    )  # fmt: skip
    p.add_argument("--repeats", type=int, default=5,
                   help="runs per figure; the median is reported")  # fmt: skip
    p.add_argument("--single-steps", type=int, default=20_000,
                   help="env steps per run of the single-env and Pendulum-v1 figures")  # fmt: skip
    p.add_argument("--vector-steps", type=int, default=2_000_000,
                   help="env-steps (sub-envs × steps) per run of a vector-env figure "
                        "(a twentieth below 8 sub-envs)")  # fmt: skip
    p.add_argument("--sizes", type=int, nargs="+", default=[1, 8, ANCHOR_SUB_ENVS, TARGET_SUB_ENVS],
                   help="numbers of sub-envs of the vector-env figures")  # fmt: skip
    p.add_argument("--json", type=str, metavar="PATH",
                   help="also write the figures here (default: stdout only)")  # fmt: skip
    p.add_argument("--update-readme", type=Path, action="append", default=[], metavar="FILE",
                   help="paste the speed table between <!-- perf:start --> and <!-- perf:end --> "
                        "of this file (repeatable)")  # fmt: skip
    p.add_argument("--planner-steps", type=int, default=300, metavar="N",
                   help="control steps per run of the oracle's and mpc's cost (0: skip them)")  # fmt: skip
    p.add_argument("--sweeps", action="store_true",
                   help="also time sliding-mode sweeps of the public suite (episodes/s)")  # fmt: skip
    p.add_argument("--policy", type=str, metavar="NAME",
                   help="time only the network of this packaged policy against SB3's torch "
                        "network (µs per predict call, batches of 1 and 256; needs the train "
                        "extra) (default: the env figures)")  # fmt: skip
    return p


def _policy_figures(a: argparse.Namespace) -> None:
    """``--policy``: the packaged policy's network, Rust against SB3's torch, per batch size."""
    if a.policy not in PACKAGED:
        raise UsageError(f"--policy: {a.policy!r} is not one of {', '.join(PACKAGED)}")
    print(f"CPU: {cpu_model()}; policy network on {_core.POLICY_SIMD_PATH}; torch 1 thread; "
          f"median of {a.repeats} runs, load average {_load_average():.2f}")  # fmt: skip
    for n, row in policy_net_times(a.policy, a.repeats).items():
        print(f"{a.policy} predict, batch {n:>3}: Rust {row['rust']:8.1f} µs, torch "
              f"{row['torch']:8.1f} µs per call ({row['torch'] / row['rust']:.1f}× faster)")  # fmt: skip


def _measure(a: argparse.Namespace) -> dict[str, Any]:
    """Every env figure (medians of ``--repeats`` runs), with the machine they were taken on."""
    load_before = _load_average()
    rss = vector_env_rss_mb()  # first, on a fresh heap
    ours = _median_rate(lambda: single_env_rate("HSVCentroid-v0", a.single_steps), a.repeats)
    pend = _median_rate(lambda: single_env_rate("Pendulum-v1", a.single_steps), a.repeats)
    vec = {}
    for n in a.sizes:
        steps = a.vector_steps if n >= 8 else a.vector_steps // 20
        vec[n] = _median_rate(functools.partial(vector_env_rate, n, steps), a.repeats)
    anchor_n = ANCHOR_SUB_ENVS
    cartpole = _median_rate(lambda: cartpole_vector_rate(anchor_n, a.vector_steps), a.repeats)
    minimal = _median_rate(lambda: vector_env_rate(anchor_n, a.vector_steps, "minimal"), a.repeats)
    scale_sizes = [n for n in a.sizes if n >= 64]
    one = one_thread_rates(scale_sizes, a.vector_steps, a.repeats) if scale_sizes else {}

    res = {
        "cpu": cpu_model(),
        "load_average": [load_before, _load_average()],
        "simd_path": _core.SIMD_PATH,
        "simd_lanes": _core.SIMD_LANES,
        "machine": f"{platform.machine()} {os.cpu_count()} cores, {platform.python_implementation()} "
        f"{platform.python_version()}",
        "date": time.strftime("%Y-%m-%d"),
        "repeats": a.repeats,
        "single_env_steps_per_s": ours,
        "pendulum_steps_per_s": pend,
        "single_over_pendulum": ours / pend,
        "vector_env_steps_per_s": vec,
        "vector_256_rss_mb": rss,
        "cartpole_vector_64_steps_per_s": cartpole,
        "vector_64_minimal_info_steps_per_s": minimal,
        "vector_64_minimal_over_cartpole_64": minimal / cartpole,
        "targets": TARGETS,
        "batch_threads": _core.BATCH_THREADS,
        "vector_env_one_thread_steps_per_s": one,
    }
    return res


def _main(argv: list[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    # bounds checked before any work (a figure is one run of each size, repeated)
    bounded(a.repeats, "--repeats", 1, 1000)
    if a.policy is not None:
        _policy_figures(a)
        return 0
    bounded(a.single_steps, "--single-steps", 1, MAX_STEPS_PER_RUN)
    bounded(a.vector_steps, "--vector-steps", 20, MAX_STEPS_PER_RUN)
    bounded(a.planner_steps, "--planner-steps", 0, 100_000)
    for n in a.sizes:
        bounded(n, "--sizes", 1, _core.MAX_BATCH_SIZE)
    if a.json is not None:
        a.json = str(writable_file(Path(a.json), "--json"))
    texts = marked_files(a.update_readme, ["perf"])
    res = _measure(a)
    load_before = res["load_average"][0]
    anchor_n = ANCHOR_SUB_ENVS
    vec, cartpole = res["vector_env_steps_per_s"], res["cartpole_vector_64_steps_per_s"]
    print(f"CPU: {res['cpu']}; lane kernel: {res['simd_path']} ({res['simd_lanes']} lanes)")
    print(f"machine: {res['machine']}, {res['date']}, median of {a.repeats} runs")
    print(
        f"load average (1 min) before / after: {load_before:.2f} / {res['load_average'][1]:.2f} "
        "(above 0.5 other work shares the cores: compare ratios of one run)"
    )
    if anchor_n in vec:
        res["vector_64_over_cartpole_64"] = vec[anchor_n] / cartpole
    if a.planner_steps:
        res["planner_ms_per_step"] = planner_costs(a.planner_steps, a.repeats)
    if a.sweeps:
        res["sweeps_episodes_per_s"] = sweep_rates(a.repeats)
    table = table_lines(res)
    print("\n".join(table))
    if a.update_readme:
        block = readme_block(res, table)
        with Outputs() as out:
            for path, text in texts.items():
                out.path(path).write_text(paste(text, {"perf": block}))
    if a.json:
        with Outputs() as out:
            out.path(Path(a.json), "--json").write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
