"""Distils the privileged oracle into a student that sees only the observation (DAgger).

    python -m hsv_env.train --config train/configs/student_faults.yaml --seed S --out runs/X

The teacher is the oracle of docs/benchmark.md §4 ([`hsv_env.controllers.Oracle`][hsv_env.controllers.Oracle]),
bound to the training batch itself: at every step it plans on copies of each sub-env's true
plant (state, shift, model errors, fault, delay line) and labels the state with its action. The
student is the same pipeline and network as every learned policy of the package
([`hsv_env.policies.pipeline`][hsv_env.policies.pipeline]: features of the observation, a frame history,
VecNormalize's running statistics, an SB3 PPO actor), so it ships and acts like them.

DAgger (Ross, Gordon and Bagnell 2011). Iteration i = 0 … I−1:

1. Fly ``total_timesteps / I`` environment steps of the training batch. At each step and in each
   sub-env the teacher's action is applied with probability β_i = ``beta_decay``^i, the
   student's (deterministic) action otherwise; β_0 = 1 is behaviour cloning on the teacher's own
   episodes. Every visited state is labelled with the teacher's action.
2. Refit the student on every label so far (the aggregated data set): ``epochs`` passes of Adam
   on the mean squared error between the actor's mean action and the label, the inputs
   normalised by the current statistics.
3. Validate it on the training distribution's validation episodes (seeds 900000+); the best
   iteration is ``best_model.zip``.

The label lives in the policy's action space: the teacher's deflection command a* for a
policy without a base, (a* − base)/k clipped to [−1, 1] for a residual of authority k over a
base controller (no low-pass: ``residual.filter`` must be 1), so that the applied action is a*
wherever the authority reaches it. Optionally ``fine_tune_steps`` of PPO follow, from the
distilled weights.

Why not the ``imitation`` library: its DAgger labels observations through an expert policy
``obs -> action``, while this teacher plans on the true plant behind each observation (it
needs the env, not the observation), and ``imitation`` 1.0.1 pins gymnasium ~0.29 and
stable-baselines3 ~2.2.1, older than this package's.

The metadata records the teacher's cost apart from the student's: labels, the process CPU time
and the wall time of its planning, the fits' time, and the environment steps per second.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..controllers import Oracle

#: The student's validation and fits run on one torch thread (docs/learned.md).
TORCH_THREADS = 1
#: Mixed into the run's seed for the generator of the teacher/student choices.
CHOICE_SEED_MIX = 0xDA66E5


def beta_schedule(iterations: int, decay: float) -> list[float]:
    """β_i = decay^i for i = 0 … iterations − 1 (β_0 = 1: behaviour cloning)."""
    return [float(decay**i) for i in range(iterations)]


def teacher_label(
    teacher_action: np.ndarray, base_action: np.ndarray | None, residual: dict[str, Any] | None
) -> np.ndarray:
    """The teacher's action in the policy's action space: a* itself without a base, else
    clip((a* − base)/k, −1, 1)."""
    a = np.asarray(teacher_action, dtype=np.float64)
    if residual is None:
        return np.clip(a, -1.0, 1.0)
    if base_action is None:
        raise ValueError("teacher_label: a residual policy needs the base's action")
    return np.clip((a - base_action) / float(residual["k"]), -1.0, 1.0)


class Dataset:
    """The aggregated labels: raw (unnormalised) policy inputs and their labels, grown in place."""

    def __init__(self, dim: int, capacity: int) -> None:
        self.x = np.empty((capacity, dim), dtype=np.float32)
        self.y = np.empty((capacity, 3), dtype=np.float32)
        self.n = 0

    def add(self, x: np.ndarray, y: np.ndarray) -> None:
        m = len(x)
        if self.n + m > len(self.x):
            grow = max(len(self.x), m)
            self.x = np.concatenate([self.x, np.empty((grow, self.x.shape[1]), np.float32)])
            self.y = np.concatenate([self.y, np.empty((grow, 3), np.float32)])
        self.x[self.n : self.n + m] = x
        self.y[self.n : self.n + m] = y
        self.n += m


def _actor_mean(policy: Any, obs: Any) -> Any:
    """The actor's mean action (before any clipping) of an SB3 actor-critic policy."""
    return policy.get_distribution(obs).distribution.mean


def fit(model: Any, x: np.ndarray, y: np.ndarray, epochs: int, batch_size: int, lr: float,
        rng: np.random.Generator) -> float:  # fmt: skip
    """``epochs`` passes of Adam over (x, y), x already normalised; the last pass's mean loss."""
    import torch

    policy = model.policy
    params = [
        *policy.features_extractor.parameters(),
        *policy.mlp_extractor.policy_net.parameters(),
        *policy.action_net.parameters(),
    ]
    opt = torch.optim.Adam(params, lr=lr)
    xt = torch.as_tensor(x, dtype=torch.float32)
    yt = torch.as_tensor(y, dtype=torch.float32)
    policy.set_training_mode(True)
    last = float("nan")
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(len(x)))
        total = 0.0
        for start in range(0, len(x), batch_size):
            idx = order[start : start + batch_size]
            loss = torch.nn.functional.mse_loss(_actor_mean(policy, xt[idx]), yt[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        last = total / len(x)
    policy.set_training_mode(False)
    return last


class Collector:
    """Flies the training chain (VecNormalize over the frame history over the pipeline over
    the Rust batch) with the teacher bound to the batch, and labels what it visits."""

    def __init__(self, env: Any, piped: Any, venv: Any, teacher: dict[str, Any], seed: int) -> None:
        self.env, self.piped, self.venv = env, piped, venv
        self._settings = dict(teacher)
        self._bound: Any = None
        self._oracle: Any = None
        self.rng = np.random.Generator(np.random.PCG64([int(seed), CHOICE_SEED_MIX]))
        self.obs = env.reset()
        self.labels = 0
        self.teacher_cpu_s = 0.0
        self.teacher_wall_s = 0.0
        self.env_wall_s = 0.0

    def _teacher(self) -> Any:
        core = self.venv._core  # the batch a reset may have rebuilt
        if core is not self._bound:
            self._oracle = Oracle(core, **self._settings)
            self._bound = core
        return self._oracle

    def collect(self, model: Any, steps: int, beta: float, data: Dataset) -> int:
        """``steps`` batch steps with the teacher applied with probability ``beta``; labels
        appended to ``data``; the environment steps taken."""
        n = self.venv.num_envs
        residual = self.piped.residual
        for _ in range(steps):
            c0, w0 = time.process_time(), time.perf_counter()
            a_star = np.asarray(self._teacher()(None), dtype=np.float64)
            self.teacher_cpu_s += time.process_time() - c0
            self.teacher_wall_s += time.perf_counter() - w0
            base = self.piped._base_action() if residual is not None else None
            label = teacher_label(a_star, base, residual)
            raw = self.env.get_original_obs() if hasattr(self.env, "get_original_obs") else self.obs
            data.add(np.asarray(raw, dtype=np.float32), label.astype(np.float32))
            student, _ = model.predict(self.obs, deterministic=True)
            use_teacher = self.rng.random(n) < beta
            act = np.where(use_teacher[:, None], label, student).astype(np.float32)
            w1 = time.perf_counter()
            self.obs, _, _, _ = self.env.step(act)
            self.env_wall_s += time.perf_counter() - w1
            self.labels += n
        return steps * n


def check(cfg: Any) -> None:
    """What distillation needs beyond a PPO configuration: a residual without a low-pass."""
    res = cfg.residual
    if res and float(res.get("filter", 1.0)) != 1.0:
        raise ValueError("distill: residual.filter must be 1 (the teacher's label is the action)")
    if cfg.action is not None:
        raise ValueError(
            "distill: the teacher labels deflections; an action section is not supported"
        )


def learn(model: Any, env: Any, piped: Any, venv: Any, cfg: Any, callback: Any) -> dict[str, Any]:
    """DAgger on ``model`` (its policy fitted in place); ``callback._evaluate()`` validates and
    keeps the best after each iteration, with ``model.num_timesteps`` the environment steps so
    far. Returns the distillation's record (the teacher's cost, the fits' losses)."""
    import torch
    from stable_baselines3.common.utils import configure_logger

    dc = cfg.distill
    check(cfg)
    # the validation's records go to the run's TensorBoard log, as PPO's learn() sets it up
    model.set_logger(configure_logger(0, model.tensorboard_log, "DAgger"))
    torch.set_num_threads(TORCH_THREADS)
    n = venv.num_envs
    per_iteration = max(1, cfg.total_timesteps // (dc.iterations * n))
    betas = beta_schedule(dc.iterations, dc.beta_decay)
    collector = Collector(env, piped, venv, dc.teacher, cfg.seed)
    dim = int(np.prod(env.observation_space.shape))
    data = Dataset(dim, per_iteration * n * dc.iterations)
    rng = np.random.Generator(np.random.PCG64([int(cfg.seed), CHOICE_SEED_MIX, 1]))
    vecnorm = env if hasattr(env, "normalize_obs") else None
    iterations: list[dict[str, Any]] = []
    fit_s = 0.0
    for i, beta in enumerate(betas):
        steps = collector.collect(model, per_iteration, beta, data)
        model.num_timesteps += steps
        callback.num_timesteps = model.num_timesteps
        t0 = time.perf_counter()
        x = data.x[: data.n]
        if vecnorm is not None:
            x = vecnorm.normalize_obs(x).astype(np.float32)
        loss = fit(model, x, data.y[: data.n], dc.epochs, dc.batch_size, dc.learning_rate, rng)
        fit_s += time.perf_counter() - t0
        # the labels' variance about their mean: the loss of the best constant student
        spread = float(np.mean(np.var(data.y[: data.n], axis=0)))
        iterations.append(
            {"iteration": i, "beta": beta, "labels": data.n, "loss": loss, "label_var": spread}
        )
        print(f"[dagger] iteration {i} beta={beta:.3f} labels={data.n} loss={loss:.5f} "
              f"label variance={spread:.5f}", flush=True)  # fmt: skip
        callback._evaluate()
        model.logger.record("distill/loss", loss)
        model.logger.dump(model.num_timesteps)
    if dc.fine_tune_steps:
        model.learn(dc.fine_tune_steps, callback=callback, reset_num_timesteps=False)
    return {
        "teacher": {
            "settings": dict(dc.teacher),
            "labels": collector.labels,
            "cpu_s": collector.teacher_cpu_s,
            "wall_s": collector.teacher_wall_s,
            "cpu_us_per_label": 1e6 * collector.teacher_cpu_s / max(collector.labels, 1),
        },
        "student_fit_s": fit_s,
        "rollout_env_wall_s": collector.env_wall_s,
        "iterations": iterations,
    }
