"""Trains a learned controller of HSVCentroid-v0 on the CPU (SB3 PPO or SAC, optionally residual).

    python -m hsv_env.train --config train/configs/ppo.yaml --out runs/ppo [--timesteps N]

The configuration is a [`hsv_env.train.config.TrainConfig`][hsv_env.train.config.TrainConfig] (a YAML file, ``extends:``
resolved, every key checked; ``train/README.md`` lists the shipped ones and the experiments).

SB3 PPO (or SAC: ``algorithm: sac``) over [`hsv_env.sb3.HSVVecEnv`][hsv_env.sb3.HSVVecEnv] (the Rust batch),
``torch.set_num_threads(1)``, the policy pipeline of [`hsv_env.policies.pipeline`][hsv_env.policies.pipeline] (features,
residual base controller, penalties on the residual) inside the VecEnv, frame history,
VecNormalize (with an ``oversample`` section, SB3's ``DummyVecEnv`` of ``gym.make`` envs whose
resets start a fraction of the episodes in an altitude band: [`make_training_venv`][hsv_env.train.ppo.make_training_venv]), a progress bar, TensorBoard logs in ``<out>/tb``, periodic validation on episodes
drawn from the training distribution (seeds disjoint from every shipped suite) with the best model
kept, checkpoints and ``<out>/metadata.json`` (package versions, config, steps, wall time,
env-steps/s, share of time in the environment).

Every saved model ``X.zip`` (``final_model``, ``best_model``, ``checkpoints/ckpt_<steps>``) has
beside it ``X.policy.json`` (algorithm, policy config, observation normalisation: what
[`hsv_env.policies.load`][hsv_env.policies.load] needs, the network's architecture included) and ``X_vecnormalize.json`` (the VecNormalize
statistics, to resume training: `hsv_env.policies.vecnorm.load`; no pickle). A run
directory evaluates itself: ``python -m hsv_env.evaluate <out>``. ``--export NAME`` copies the
best model into the package as a packaged policy.
"""

from __future__ import annotations

import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from .. import _core
from .. import evaluation as ev
from ..files import read_json
from ..policies import PACKAGED, SIDECAR_SUFFIX, LearnedPolicy, policy_entry, weights
from ..policies import vecnorm as vn
from ..policies.pipeline import PolicyInputVecEnv, feature_config, residual_config
from ..tuning import tuning
from .config import ALGORITHMS, CurriculumStage, OversampleConfig, TrainConfig
from .config import load_config as _load_typed
from .distill import learn as distill

#: The shipped ``ppo`` configuration, relative to a checkout of the repository.
DEFAULT_CONFIG = Path("train") / "configs" / "ppo.yaml"
#: Where ``--export`` writes a packaged policy: the package's policies folder.
POLICIES_DIR = Path(__file__).resolve().parents[1] / "policies"


def load_config(path: str | Path) -> dict[str, Any]:
    """A configuration file as a plain mapping: its ``extends`` chain resolved, every key checked
    and every default filled in ([`TrainConfig.to_dict`][hsv_env.train.config.TrainConfig.to_dict]); edit it and pass it to [`run`][hsv_env.train.ppo.run]."""
    return _load_typed(path).to_dict()


def as_config(config: str | Path | dict[str, Any] | TrainConfig) -> TrainConfig:
    """The typed configuration of a file path, a mapping or a [`TrainConfig`][hsv_env.train.config.TrainConfig]."""
    if isinstance(config, TrainConfig):
        return config
    if isinstance(config, dict):
        return TrainConfig.from_dict(config)
    return _load_typed(config)


def _int(cfg: dict[str, Any], key: str, low: int, high: int, default: Any = None) -> int:
    v = cfg.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
        raise ValueError(f"{key}: expected an integer in [{low}, {high}], got {v!r}")
    return v


def check_config(cfg: dict[str, Any]) -> None:
    """Checks what training needs before anything starts: ``algorithm``, ``seed``, ``num_envs``,
    ``total_timesteps`` (>= 1), ``frame_stack``, the ``features``/``residual``/``oversample``
    sections, and the section types."""
    algo = str(cfg.get("algorithm", "ppo")).lower()
    if algo not in ALGORITHMS:
        raise ValueError(
            f"algorithm: {cfg.get('algorithm')!r} is not one of {', '.join(ALGORITHMS)}"
        )
    _int(cfg, "seed", 0, 2**32 - 1)
    _int(cfg, "num_envs", 1, _core.MAX_BATCH_SIZE)
    _int(cfg, "total_timesteps", 1, 10**12)
    _int(cfg, "frame_stack", 1, _core.MAX_HISTORY, 1)
    _int(cfg, "torch_threads", 1, 1024, 1)
    _int(cfg, "checkpoint_freq_steps", 0, 10**12, 0)
    for key in ("env", "ppo", "sac", "policy", "eval", "vec_normalize", "penalty", "features",
                "oversample"):  # fmt: skip
        if cfg.get(key) is not None and not isinstance(cfg[key], dict):
            raise ValueError(f"{key}: expected a mapping, got {type(cfg[key]).__name__}")
    if cfg.get("curriculum") is not None and not isinstance(cfg["curriculum"], list | tuple):
        raise ValueError(f"curriculum: expected a list, got {type(cfg['curriculum']).__name__}")
    feature_config(cfg.get("features"))
    residual_config(cfg.get("residual"))
    oversample_config(cfg.get("oversample"))
    eval_cfg = cfg.get("eval") or {}
    _int(eval_cfg, "freq_steps", 0, 10**12, 0)
    _int(eval_cfg, "per_severity", 1, 1000, 4)


class _TimedEnv:
    """Wraps a VecEnv's step_wait/reset to measure the time spent in the environment."""

    def __init__(self, venv: Any) -> None:
        self.venv = venv
        self.seconds = 0.0
        self.steps = 0
        inner_step = venv.step_wait
        inner_reset = venv.reset

        def step_wait():
            t0 = time.perf_counter()
            out = inner_step()
            self.seconds += time.perf_counter() - t0
            self.steps += venv.num_envs
            return out

        def reset():
            t0 = time.perf_counter()
            out = inner_reset()
            self.seconds += time.perf_counter() - t0
            return out

        venv.step_wait = step_wait
        venv.reset = reset


#: mixed into a sub-env's seed for the generator of its oversampling draws
OVERSAMPLE_SEED_MIX = 0x0A17_17DE


class CornerOversampling(gym.Wrapper):
    """Starts a ``fraction`` of the episodes at an initial altitude drawn uniformly from
    ``altitude`` = (lo, hi) m (the explicit reset option ``initial.altitude``, which the core
    checks; every other quantity is drawn by the env as usual, Mach at that altitude included),
    the others from the env's own distribution. Its draws come from its own PCG64 generator,
    seeded from the sub-env's seed at a seeded reset, so a run is reproducible. Training only:
    validation and evaluation episodes are drawn from the unmodified distribution."""

    def __init__(self, env: Any, altitude: tuple[float, float], fraction: float) -> None:
        super().__init__(env)
        self.lo, self.hi = float(altitude[0]), float(altitude[1])
        self.fraction = float(fraction)
        self._rng = np.random.Generator(np.random.PCG64([0, OVERSAMPLE_SEED_MIX]))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        if seed is not None:
            self._rng = np.random.Generator(np.random.PCG64([int(seed), OVERSAMPLE_SEED_MIX]))
        opts = dict(options or {})
        u, h = self._rng.random(), self._rng.uniform(self.lo, self.hi)  # two draws every reset
        if u < self.fraction and "initial" not in opts:
            opts["initial"] = {"altitude": float(h)}
        return self.env.reset(seed=seed, options=opts or None)


def oversample_config(cfg: dict[str, Any] | None) -> OversampleConfig | None:
    """The checked ``oversample`` section ([`OversampleConfig`][hsv_env.train.config.OversampleConfig]): ``{"altitude": [lo, hi]
    (m), "fraction": f}``; the bounds of an initial altitude are the core's, which checks each draw."""
    return OversampleConfig.from_dict(cfg) if cfg else None


def make_training_venv(config: dict[str, Any] | TrainConfig) -> Any:
    """The training VecEnv: the Rust batch (``HSVVecEnv``), or, with an ``oversample`` section,
    SB3's ``DummyVecEnv`` of ``gym.make`` envs (same env, same 1000-step limit, same seeds
    seed + i) whose resets oversample an altitude band of the corridor."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from hsv_env.sb3 import HSVVecEnv

    cfg = as_config(config)
    env_kwargs = cfg.env_kwargs()
    n, seed = cfg.num_envs, cfg.seed
    over = cfg.oversample
    if over is None:
        return HSVVecEnv(n, seed=seed, **env_kwargs)

    def make() -> Any:
        return CornerOversampling(
            gym.make("HSVCentroid-v0", **env_kwargs), over.altitude, over.fraction
        )

    venv = DummyVecEnv([make] * n)
    venv.seed(seed)
    return venv


class Curriculum:
    """Applies the ``curriculum`` stages of a configuration to the training batch: the stage
    of the last ``timestep`` reached is set with ``HSVVecEnv.set_conditions`` (each sub-env
    draws from it at its next autoreset), once per stage."""

    def __init__(self, venv: Any, stages: tuple[CurriculumStage, ...]) -> None:
        if stages and not hasattr(venv, "set_conditions"):
            raise ValueError(
                "curriculum: the training VecEnv has no set_conditions (not the Rust batch)"
            )
        self.venv, self.stages, self.current = venv, stages, -1

    def update(self, timesteps: int) -> bool:
        """Sets the stage of ``timesteps`` if it is not the current one; whether it did."""
        reached = [i for i, s in enumerate(self.stages) if s.timestep <= timesteps]
        if not reached or reached[-1] == self.current:
            return False
        self.current = reached[-1]
        self.venv.set_conditions(self.stages[self.current].conditions)
        return True


VALIDATION_SEED_BASE = 900_000  # validation episodes: seeds 900000 + 1000·severity_index + k


def policy_config(cfg: TrainConfig) -> dict[str, Any]:
    """The part of a training config that acting needs (saved beside every model); a residual
    base's gains are pinned to their values at training time."""
    return {
        "frame_stack": cfg.frame_stack,
        "features": dict(cfg.features or {}),
        "residual": residual_config(cfg.residual, pin_gains=True),
        "env_kwargs": cfg.env_kwargs(),
        "action": cfg.action,
    }


def acting_algorithm(cfg: TrainConfig) -> str:
    """The SB3 model that acts: SAC's, or PPO's (also the network a ``dagger`` run distils)."""
    return "sac" if cfg.algorithm == "sac" else "ppo"


def save_model(model: Any, vecnorm: Any, cfg: TrainConfig, path: Path) -> None:
    """Saves ``path`` (.zip) with its sidecar ``<stem>.policy.json`` and ``<stem>_vecnormalize.json``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    entry = policy_entry(acting_algorithm(cfg), policy_config(cfg), vecnorm, model)
    path.with_name(path.stem + SIDECAR_SUFFIX).write_text(json.dumps(entry))
    if vecnorm is not None:
        vn.save(vecnorm, path.with_name(path.stem + vn.SUFFIX))


def validation_suite(env_kwargs: dict[str, Any], per_severity: int) -> dict[str, Any]:
    return ev.draw_suite(env_kwargs, per_severity, VALIDATION_SEED_BASE, name="validation")


def evaluate_model(
    model: Any, vecnorm: Any, cfg: TrainConfig, suite: dict[str, Any]
) -> dict[str, Any]:
    entry = policy_entry(acting_algorithm(cfg), policy_config(cfg), vecnorm)
    policy = LearnedPolicy(
        model, entry["policy_config"], entry["obs_norm"], algorithm=entry["algorithm"]
    )
    res = ev.run_suite(policy, suite, batched=True, env_kwargs=_eval_env_kwargs(cfg))
    m0 = res[0].metrics
    # the attitude task's metrics (docs/attitude.md) where the episodes fly it
    whole = "angle_rms" if "angle_rms" in m0 else "rms"
    key = next((k for k in ("angle_rms_after_onset", "rms_after_onset") if k in m0), whole)
    return {
        "success_rate": float(np.mean([r.success for r in res])),
        "rms_mean": float(np.mean([r.metrics[whole] for r in res])),
        "score_metric": key,
        # an episode that ended before the onset has no rms_after_onset (NaN): its whole-episode
        # RMS stands in, so a failing policy still gets a finite, comparable score
        "score_rms": float(
            np.mean(
                [r.metrics[key] if np.isfinite(r.metrics[key]) else r.metrics[whole] for r in res]
            )
        ),
        "control_variation": float(np.mean([r.metrics["control_variation"] for r in res])),
    }


def _eval_env_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    return ev.evaluation_env_kwargs(cfg.env_kwargs())


def _make_model(cfg: TrainConfig, env: Any, out: Path, actor_mask: np.ndarray | None = None) -> Any:
    """The SB3 model; ``actor_mask`` (the pipeline's `ObsFeatures.actor_mask`, stacked) is
    required with ``features.privileged``."""
    import torch
    from stable_baselines3 import PPO, SAC

    algo = acting_algorithm(cfg)
    pol = cfg.policy
    act = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[pol.activation]
    policy_kwargs: dict[str, Any] = {"net_arch": list(pol.net_arch), "activation_fn": act}
    if pol.log_std_init is not None:
        policy_kwargs["log_std_init"] = pol.log_std_init
    common: dict[str, Any] = {
        "seed": cfg.seed,
        "device": "cpu",
        "tensorboard_log": str(out / "tb"),
        "verbose": 0,
    }
    if algo == "ppo":
        kw: dict[str, Any] = dict(cfg.ppo)
        if kw.pop("learning_rate_schedule", "constant") == "linear":
            lr0 = float(kw["learning_rate"])
            kw["learning_rate"] = lambda progress_remaining: lr0 * progress_remaining
        policy: Any = "MlpPolicy"
        feats = feature_config(cfg.features)
        if feats["privileged"]:
            # asymmetric actor-critic: the critic-only block is masked out of the actor's input
            from hsv_env.policies.asymmetric import AsymmetricActorCriticPolicy

            policy = AsymmetricActorCriticPolicy
            if actor_mask is None or actor_mask.shape != env.observation_space.shape:
                raise ValueError("features.privileged: the actor mask must match the observation")
            policy_kwargs["actor_mask"] = actor_mask.tolist()
        model: Any = PPO(policy, env, policy_kwargs=policy_kwargs, **common, **kw)
    elif algo == "sac":
        if feature_config(cfg.features)["privileged"]:
            raise ValueError(
                "features.privileged (an asymmetric critic) is implemented for PPO only"
            )
        kw = dict(cfg.sac)  # SB3's keywords: SB3 checks them
        model = SAC("MlpPolicy", env, policy_kwargs=policy_kwargs, **common, **kw)
    else:
        raise ValueError(f"algorithm: {algo!r} is not one of ppo, sac")
    if pol.zero_init_head:
        _zero_action_head(model)
    return model


def _zero_action_head(model: Any) -> None:
    """π starts at zero: the residual policy starts as its base controller."""
    import torch

    with torch.no_grad():
        head = getattr(model.policy, "action_net", None)  # PPO
        if head is None:
            head = model.policy.actor.mu  # SAC
        head.weight.zero_()
        head.bias.zero_()


def run(
    config: str | Path | dict[str, Any] | TrainConfig = DEFAULT_CONFIG,
    out_dir: str | Path = "runs/ppo",
    total_timesteps: int | None = None,
    seed: int | None = None,
    progress_bar: bool = True,
    eval_freq: int | None = None,
    export: str | bool | None = None,
) -> dict[str, Any]:
    """Trains and returns the metadata dict (also written to ``<out>/metadata.json``). On Ctrl-C
    the policy reached is saved (``final_model.zip``), validated (``best_model.zip`` if it is the
    best so far; a second Ctrl-C skips this), the metadata written with ``"interrupted": true``,
    and `KeyboardInterrupt` raised again. Runs
    inside a tuning context (`hsv_env.tuning`): the checkpoint is chosen on validation
    episodes (tuning seeds), and reading a shipped suite fails."""
    with tuning("python -m hsv_env.train"):
        return _run(config, out_dir, total_timesteps, seed, progress_bar, eval_freq, export)


def _checked_config(
    config: str | Path | dict[str, Any] | TrainConfig,
    total_timesteps: int | None,
    seed: int | None,
    eval_freq: int | None,
    export: str | bool | None,
) -> TrainConfig:
    """The configuration with the command line's overrides, checked with the ``--export``
    name before anything is built or trained."""
    cfg = as_config(config)
    if total_timesteps is not None:
        cfg = cfg.replace(total_timesteps=int(total_timesteps))
    if seed is not None:
        cfg = cfg.replace(seed=int(seed))
    if eval_freq is not None:
        cfg = cfg.replace(eval={**cfg.to_dict()["eval"], "freq_steps": int(eval_freq)})
    check_config(cfg.to_dict())  # everything checked before anything is built or trained
    if export:
        name = export if isinstance(export, str) else "ppo"
        if name not in PACKAGED:
            raise ValueError(
                f"--export: {name!r} is not a packaged policy name ({', '.join(PACKAGED)})"
            )
    return cfg


def _validation_callback(cfg: TrainConfig, vecnorm: Any, out: Path, val_suite: dict[str, Any],
                         curriculum: Curriculum, curve: list[dict[str, Any]],
                         best: dict[str, Any], clock: dict[str, float]) -> Any:  # fmt: skip
    """The SB3 callback of a run: the curriculum's stages, the periodic validation (into
    ``curve``; ``best_model.zip`` when it beats ``best``) and the checkpoints; ``clock["start"]``
    is when training started."""
    from stable_baselines3.common.callbacks import BaseCallback

    ev_cfg = cfg.eval
    ck = cfg.checkpoint_freq_steps

    class Callback(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_eval = ev_cfg.freq_steps or None
            self.next_ck = ck or None

        def _on_step(self) -> bool:
            if curriculum.update(self.num_timesteps):
                print(f"[curriculum] steps={self.num_timesteps} stage={curriculum.current}",
                      flush=True)  # fmt: skip
            if self.next_eval is not None and self.num_timesteps >= self.next_eval:
                self.next_eval += ev_cfg.freq_steps
                self._evaluate()
            if self.next_ck is not None and self.num_timesteps >= self.next_ck:
                self.next_ck += ck
                save_model(
                    self.model, vecnorm, cfg, out / "checkpoints" / f"ckpt_{self.num_timesteps}.zip"
                )
            return True

        def _evaluate(self) -> None:
            r = evaluate_model(self.model, vecnorm, cfg, val_suite)
            score = r["success_rate"] * 100.0 - r["score_rms"]
            entry = {
                "timesteps": int(self.num_timesteps),
                "wall_s": time.perf_counter() - clock["start"],
                **r,
            }
            curve.append(entry)
            if self.num_timesteps > 0:
                self.logger.record("eval/success_rate", r["success_rate"])
                self.logger.record("eval/rms_mean", r["rms_mean"])
            if score > best["score"]:
                best.update(score=score, **entry)
                save_model(self.model, vecnorm, cfg, out / "best_model.zip")
            print(f"[eval] steps={entry['timesteps']} success={r['success_rate']:.2f} "
                  f"{r['score_metric']}={r['score_rms']:.4f} rms={r['rms_mean']:.4f} deg/s "
                  f"var={r['control_variation']:.3f}", flush=True)  # fmt: skip

    return Callback()


def _metadata(cfg: TrainConfig, model: Any, wall: float, physics: Any, pipeline: Any,
              val_suite: dict[str, Any], curve: list[dict[str, Any]], best: dict[str, Any],
              interrupted: bool, distilled: dict[str, Any] | None) -> dict[str, Any]:  # fmt: skip
    """``metadata.json`` of a run: what was trained, how fast, its validation (and, for a
    ``dagger`` run, its distillation) and versions."""
    import gymnasium
    import stable_baselines3
    import torch

    return {
        "interrupted": interrupted,
        "env_id": cfg.env_id,
        "algorithm": cfg.algorithm.upper(),
        "config": cfg.to_dict(),
        "policy_config": policy_config(cfg),
        "timesteps": int(model.num_timesteps),
        "wall_time_s": wall,
        # the whole process's CPU time (every thread, the teacher's planning included)
        "cpu_time_s": time.process_time(),
        "env_steps_per_s": model.num_timesteps / wall,
        "env_time_s": physics.seconds,
        "env_time_share": physics.seconds / wall,
        "pipeline_time_share": pipeline.seconds / wall,
        "validation": {
            "seed_base": VALIDATION_SEED_BASE,
            "episodes": len(val_suite["episodes"]),
            "score": "100·success − mean " + curve[-1]["score_metric"],
        },  # fmt: skip
        "best": {k: v for k, v in best.items() if k != "score"},
        "learning_curve": curve,
        **({"distillation": distilled} if distilled is not None else {}),
        "versions": {
            "hsv_env": _core.__version__,
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "gymnasium": gymnasium.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },  # fmt: skip
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "cpu": ev.cpu_model(),
        "command": run_command(sys.argv),
    }


def _run(
    config: str | Path | dict[str, Any] | TrainConfig,
    out_dir: str | Path,
    total_timesteps: int | None,
    seed: int | None,
    progress_bar: bool,
    eval_freq: int | None,
    export: str | bool | None,
) -> dict[str, Any]:
    import torch
    from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

    cfg = _checked_config(config, total_timesteps, seed, eval_freq, export)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out: {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(cfg.torch_threads)
    torch.manual_seed(cfg.seed)

    env_kwargs = cfg.env_kwargs()
    venv = make_training_venv(cfg)
    physics = _TimedEnv(venv)
    piped = PolicyInputVecEnv(venv, cfg.features, cfg.residual, cfg.penalty, cfg.action)
    pipeline = _TimedEnv(piped)
    stack = cfg.frame_stack
    stacked = VecFrameStack(piped, stack) if stack > 1 else piped
    vn_cfg = cfg.vec_normalize
    env = VecNormalize(stacked, **vn_cfg) if vn_cfg else stacked
    vecnorm = env if vn_cfg else None
    model = _make_model(cfg, env, out, piped.features.actor_mask(stack))
    curve: list[dict[str, Any]] = []
    val_suite = validation_suite(env_kwargs, cfg.eval.per_severity)
    best: dict[str, Any] = {"score": -np.inf}

    curriculum = Curriculum(venv, cfg.curriculum)

    clock = {"start": 0.0}
    cb = _validation_callback(cfg, vecnorm, out, val_suite, curriculum, curve, best, clock)
    clock["start"] = t_start = time.perf_counter()
    cb.init_callback(model)
    cb._evaluate()  # step 0: the untrained policy (for a residual, its base controller)
    curriculum.update(0)  # a stage at timestep 0 sets the first episodes' distribution
    interrupted = False
    distilled: dict[str, Any] | None = None
    try:
        if cfg.algorithm == "dagger":
            distilled = distill(model, env, piped, venv, cfg, cb)
        else:
            model.learn(cfg.total_timesteps, callback=cb, progress_bar=progress_bar)
    except KeyboardInterrupt:  # Ctrl-C: keep what was learnt, then stop (raised again below)
        interrupted = True
    wall = time.perf_counter() - t_start
    if interrupted:  # saved first, so that a second Ctrl-C during the validation loses nothing
        save_model(model, vecnorm, cfg, out / "final_model.zip")
    try:
        cb._evaluate()  # the policy reached; best_model.zip if it is the best so far
    except KeyboardInterrupt:
        if not interrupted:
            raise
    save_model(model, vecnorm, cfg, out / "final_model.zip")
    meta = _metadata(
        cfg, model, wall, physics, pipeline, val_suite, curve, best, interrupted, distilled
    )
    (out / "metadata.json").write_text(json.dumps(meta, indent=2, default=str))
    if interrupted:
        raise KeyboardInterrupt
    if export:
        export_policy(out, export if isinstance(export, str) else "ppo")
    return meta


def run_command(argv: list[str]) -> str:
    """The command line of a training run as a user types it: ``python -m hsv_env.train ARGS``
    when the module ran (not the absolute path of its ``__main__.py``), else ``argv`` as given."""
    if argv and Path(argv[0]).as_posix().endswith("hsv_env/train/__main__.py"):
        return " ".join(["python -m hsv_env.train", *argv[1:]])
    return " ".join(argv)


def median_seed(runs: list[str | Path]) -> tuple[Path, dict[str, Any]]:
    """The run of ``runs`` (the seeds of one configuration) that ships: the median by validation
    score (its best checkpoint's mean rms_after_onset), not the best (docs/benchmark.md §4); with
    the ``seed_selection`` record of a packaged policy."""
    if len(runs) % 2 == 0:
        raise ValueError(f"median_seed: an odd number of runs, got {len(runs)}")
    metas = {Path(r): read_json(Path(r) / "metadata.json", "metadata") for r in runs}
    score = {r: float(m["best"]["score_rms"]) for r, m in metas.items()}
    order = sorted(score, key=score.__getitem__)
    chosen = order[len(order) // 2]
    seed = {r: m["config"]["seed"] for r, m in metas.items()}
    episodes = metas[chosen]["validation"]["episodes"]
    record = {
        "rule": f"the median of {len(runs)} seeds by validation score (best-checkpoint "
        f"rms_after_onset, {episodes} validation episodes, seeds {VALIDATION_SEED_BASE}+), not the best",
        "validation_score_rms_after_onset_deg_s": {f"seed {seed[r]}": round(score[r], 4) for r in metas},
        "shipped": f"seed {seed[chosen]}",
    }  # fmt: skip
    return chosen, record


def export_policy(
    run_dir: str | Path | list[str | Path], name: str = "ppo", model: str = "best_model.zip"
) -> Path:
    """Copies a run's model into the package's policies folder as the packaged policy ``name``: its weights
    (``<stem>.pth``, the zip's ``policy.pth``: tensors only) and ``<stem>.json`` (the run's
    metadata plus its ``"policy"`` entry, the architecture included). Given the runs of several
    seeds, exports their [`median_seed`][hsv_env.train.ppo.median_seed] with its ``seed_selection`` record."""
    import zipfile

    if name not in PACKAGED:
        raise ValueError(f"export: {name!r} is not a packaged policy name ({', '.join(PACKAGED)})")
    selection = None
    if isinstance(run_dir, list):
        run_dir, selection = median_seed(run_dir)
    run_dir = Path(run_dir)
    src = run_dir / model
    dest = POLICIES_DIR
    stem = PACKAGED[name]
    meta = read_json(run_dir / "metadata.json", "metadata")
    meta["policy"] = read_json(src.with_name(src.stem + SIDECAR_SUFFIX), "sidecar")
    if meta["policy"].get("model") is None:
        meta["policy"]["model"] = weights.legacy_model_spec(src)
    with zipfile.ZipFile(src) as z:
        (dest / f"{stem}.pth").write_bytes(z.read(weights.WEIGHTS_MEMBER))
    meta["exported_model"] = model
    meta.pop("learning_curve_all_seeds", None)
    if selection is not None:
        meta["seed_selection"] = selection
    (dest / f"{stem}.json").write_text(json.dumps(meta, indent=1, default=str))
    return dest / f"{stem}.pth"
