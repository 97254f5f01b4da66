"""``HSVVecEnv``: a Stable-Baselines3 ``VecEnv`` of HSVCentroid-v0 on the Rust batch.

SB3 steps its vector envs with same-step autoreset: when sub-env i finishes, the observation
returned for it is already the first one of its next episode, and ``infos[i]`` holds

- ``"terminal_observation"``: the last observation of the finished episode;
- ``"TimeLimit.truncated"``: ``True`` when it hit ``max_episode_steps`` without terminating;
- ``"episode"``: ``{"r": return, "l": length, "t": seconds since creation}`` (what SB3's
  ``Monitor`` adds, so PPO logs ``ep_rew_mean``/``ep_len_mean`` without a ``VecMonitor``);
- ``"termination_reason"`` (one of ``hsv_env._core.TERMINATION_REASONS``) when terminated.

The other sub-envs get an empty dict: the per-step work is vectorised and nothing per-env is
built unless an episode ends.

Seeding follows SB3 and the native vector env: sub-env i is an ordinary HSVCentroid-v0 env whose
generator is seeded with ``seed + i``, so after ``venv.seed(s); venv.reset()`` (or
``HSVVecEnv(n, seed=s).reset()``) sub-env i flies exactly what a single env flies after
``reset(seed=s + i)``, and its later episodes are those of the single env's ``reset()`` without a
seed. Without any seed the generators are seeded with 0 + i (deterministic, like the single env).

Example (a real run uses ``learn(1_000_000)`` or more, and the defaults of ``n_steps``):

>>> import torch
>>> from stable_baselines3 import PPO
>>> from hsv_env.sb3 import HSVVecEnv
>>> torch.set_num_threads(1)
>>> venv = HSVVecEnv(8, seed=0, severity="severe")
>>> model = PPO("MlpPolicy", venv, n_steps=16, batch_size=64, seed=0).learn(128)
>>> model.num_timesteps
128
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.error import ClosedEnvironmentError
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from . import _core
from .config import ENV_DEFAULTS
from .errors import InvalidInputError
from .observation import OBS_BOUND

TERMINATION_REASONS: tuple[str, ...] = tuple(_core.TERMINATION_REASONS)

#: Attributes whose change rebuilds the batch at the next reset (the constructor keywords).
CONFIG_KEYS: tuple[str, ...] = tuple(ENV_DEFAULTS)


class HSVVecEnv(VecEnv):
    """``num_envs`` HSVCentroid-v0 envs stepped together in Rust, with SB3's VecEnv API.

    Args:
        num_envs: number of sub-envs.
        seed: if given, the first [`reset`][hsv_env.sb3.HSVVecEnv.reset] seeds sub-env i with ``seed + i`` (exactly as
            ``venv.seed(seed)`` before it would).
        max_episode_steps: episode length before truncation (default: the task's, ``MAX_EPISODE_STEPS`` =
            1000 = 10 s, at most ``MAX_EPISODE_STEPS_LIMIT``).
        render_mode: only ``None`` (the batch does not render; use the single env).
        **env_kwargs: the keyword arguments of [`HSVCentroidEnv`][hsv_env.envs.HSVCentroidEnv]
            (``severity``, ``obs_noise``, ...), shared by every sub-env.

    ``get_attr(name)`` returns per-env values of ``render_mode`` (``None``), every constructor
    keyword (``severity``, ``kappa``, ..., ``max_episode_steps``), ``scenario`` (the nested
    resolved scenario of each sub-env, replayable through ``reset(options=...)`` of a single
    env), ``observation_space``, ``action_space``, ``metadata`` and anything set through
    ``set_attr``. ``set_attr`` on a constructor keyword is checked at once (a bad value raises
    and changes nothing), applies to every sub-env (the batch shares one configuration: passing
    a strict subset of indices raises; the value is validated by the core exactly as the
    constructor does) and takes effect at the next [`reset`][hsv_env.sb3.HSVVecEnv.reset], which
    rebuilds the batch; if no seed was set with [`seed`][hsv_env.sb3.HSVVecEnv.seed] before that reset, the rebuilt
    sub-envs are seeded from a seed derived deterministically from the previous one. Other
    names are stored per sub-env and returned by ``get_attr``. ``env_method`` supports
    ``scenario``, ``set_conditions``, ``get_wrapper_attr``, ``set_wrapper_attr``,
    ``has_wrapper_attr`` and ``render``.

    [`set_conditions`][hsv_env.sb3.HSVVecEnv.set_conditions] (also ``env_method("set_conditions", conditions)``, for every
    sub-env) changes the condition set of the later episodes without a rebuild: it takes effect
    at each sub-env's next autoreset or reset, for a curriculum.

    ``set_options(options)`` is honoured at the next reset (once). A list of different dicts
    (one per sub-env) is accepted only for a reset without a seed (and without a pending
    rebuild), where sub-env i then continues its own generator exactly as a single env's
    ``reset(options=options[i])``; with a seed it raises. ``reset_infos[i]`` holds
    ``{"scenario": ...}`` of sub-env i's current episode (updated at autoresets too).
    """

    def __init__(
        self,
        num_envs: int = 1,
        seed: int | None = None,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        **env_kwargs: Any,
    ) -> None:
        if max_episode_steps is None:  # the task's episode length (10 s rates, 20 s angles)
            attitude = env_kwargs.get("task") == "attitude"
            max_episode_steps = (
                _core.ATTITUDE_EPISODE_STEPS if attitude else _core.MAX_EPISODE_STEPS
            )
        if render_mode is not None:
            raise InvalidInputError("render_mode: HSVVecEnv does not render; use a single env")
        self._kwargs: dict[str, Any] = dict(env_kwargs)
        self._kwargs.pop("max_episode_steps", None)
        # The core validates num_envs, seed, max_episode_steps and every keyword.
        self._core = _core.EnvBatch(self._kwargs, num_envs, seed, max_episode_steps, "SameStep")
        num_envs = self._core.num_envs
        self._max_steps = max_episode_steps
        base = 0 if seed is None else int(seed)
        self._base_seed = base
        self._rebuild = False
        self._rebuilds = 0
        self._extra: list[dict[str, Any]] = [{} for _ in range(num_envs)]
        self._actions: np.ndarray | None = None
        self._closed = False
        dim = self._core.obs_dim
        self._single_observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (dim,), np.float32)
        self._single_action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self._ep_return = np.zeros(num_envs, dtype=np.float64)
        self._ep_length = np.zeros(num_envs, dtype=np.int64)
        self._t_start = time.time()
        super().__init__(num_envs, self._single_observation_space, self._single_action_space)
        if seed is not None:
            self._seeds = [base + i for i in range(num_envs)]

    # -- seeds and options of the next reset -------------------------------------------------
    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        """Seeds sub-env i with ``seed + i`` at the next reset (``seed`` checked now)."""
        if seed is not None:
            _core.check_seed(seed)
            _core.check_seed(seed + self.num_envs - 1)
        return super().seed(seed)

    def _pending_seed(self) -> int | None:
        seeds = list(self._seeds)
        if all(s is None for s in seeds):
            return None
        first = seeds[0]
        if first is None or any(s is None for s in seeds):
            raise InvalidInputError(
                "seed: either every sub-env is seeded (seed + i) or none; got " + repr(seeds)
            )
        if not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds) or seeds != [
            first + i for i in range(self.num_envs)
        ]:
            raise InvalidInputError(
                "seed: sub-env i must be seeded with seed + i (use venv.seed(seed)); got "
                + repr(seeds)
            )
        return first

    def _pending_options(self, seeded: bool) -> dict[str, Any] | list[dict[str, Any]]:
        """One options dict for every sub-env, or a list of them (one per sub-env)."""
        opts = [o or {} for o in self._options]
        first = opts[0]
        if all(o == first for o in opts[1:]):
            return first
        if seeded or not hasattr(self._core, "reset_each"):
            raise InvalidInputError(
                "options: different options per sub-env cannot be combined with a seed (or a "
                "configuration change); pass one dict to set_options() or reset without seeding"
            )
        return opts

    @staticmethod
    def _reset_core(core: Any, seed: int | None, options: Any) -> np.ndarray:
        if isinstance(options, list):
            return core.reset_each(options)
        return core.reset(seed, options)

    # -- VecEnv API --------------------------------------------------------------------------
    def _check_open(self) -> None:
        if self._closed:
            raise ClosedEnvironmentError("HSVVecEnv: the env is closed; create a new one")

    def reset(self) -> VecEnvObs:
        """Resets every sub-env (with the seeds of [`seed`][hsv_env.sb3.HSVVecEnv.seed] and the options of
        ``set_options``, used once: a reset that fails on them drops them, so that the next
        reset does not fail again) and returns the observations (num_envs, dim) float32."""
        self._check_open()
        try:
            return self._reset()
        except Exception:
            self._reset_options()
            raise

    def _reset(self) -> VecEnvObs:
        seed = self._pending_seed()
        options = self._pending_options(seeded=seed is not None or self._rebuild)
        if self._rebuild:
            if seed is None:
                seed = int(
                    np.random.SeedSequence([self._base_seed, self._rebuilds + 1]).generate_state(
                        1, np.uint64
                    )[0]
                    >> np.uint64(1)
                )
            core = _core.EnvBatch(self._kwargs, self.num_envs, seed, self._max_steps, "SameStep")
            obs = self._reset_core(core, seed, options)
            self._core = core
            self._rebuild = False
            self._rebuilds += 1
            self._base_seed = seed
        else:
            obs = self._reset_core(self._core, seed, options)
            if seed is not None:
                self._base_seed = seed
        self._ep_return[:] = 0.0
        self._ep_length[:] = 0
        self.reset_infos = [{"scenario": s} for s in self._scenarios(range(self.num_envs))]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._check_open()
        # copied (a masked array kept one, so that the core refuses its masked entries); the core
        # checks dtype and shape
        self._actions = np.array(actions, copy=True, subok=True)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise InvalidInputError("actions: step_wait() called without step_async()")
        obs, rewards, terminated, truncated = self._core.step(self._actions)
        self._actions = None
        self._ep_return += rewards
        self._ep_length += 1
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if dones.any():
            final_obs, _ = self._core.final_observations()
            codes = self._core.termination_codes() if terminated.any() else None
            elapsed = round(time.time() - self._t_start, 6)
            for i in np.flatnonzero(dones):
                info: dict[str, Any] = {
                    "terminal_observation": final_obs[i],
                    "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                    "episode": {
                        "r": round(float(self._ep_return[i]), 6),
                        "l": int(self._ep_length[i]),
                        "t": elapsed,
                    },
                }
                if terminated[i] and codes is not None and codes[i] >= 0:
                    info["termination_reason"] = TERMINATION_REASONS[codes[i]]
                infos[i] = info
                self.reset_infos[i] = {"scenario": self._core.scenario(int(i))}
            self._ep_return[dones] = 0.0
            self._ep_length[dones] = 0
        return obs, rewards, dones, infos

    def close(self) -> None:
        self._closed = True

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs

    # -- attributes and methods of the sub-envs ----------------------------------------------
    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, slice):  # a slice of the sub-envs, as for a list
            return list(range(self.num_envs)[indices])
        if isinstance(indices, (int, np.integer)):
            idx = [indices]
        else:
            try:
                idx = list(indices)
            except TypeError:
                raise InvalidInputError(
                    f"indices: expected None, an index, a slice or a list of indices, "
                    f"got {type(indices).__name__}"
                ) from None
        out = []
        for i in idx:
            if (
                isinstance(i, bool)
                or not isinstance(i, (int, np.integer))
                or not 0 <= i < self.num_envs
            ):
                raise InvalidInputError(f"indices: no sub-env {i} (num_envs = {self.num_envs})")
            out.append(i)
        return out

    def _scenarios(self, indices: Iterable[int]) -> list[dict[str, Any]]:
        return [self._core.scenario(i) for i in indices]

    def _config_value(self, name: str) -> Any:
        if name == "max_episode_steps":
            return self._max_steps
        return self._kwargs.get(name, ENV_DEFAULTS[name])

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        idx = self._indices(indices)
        if attr_name == "scenario":
            return self._scenarios(idx)
        out = []
        for i in idx:
            if attr_name in self._extra[i]:
                out.append(self._extra[i][attr_name])
            elif attr_name == "render_mode":
                out.append(None)
            elif attr_name in CONFIG_KEYS:
                out.append(self._config_value(attr_name))
            elif attr_name == "observation_space":
                out.append(self._single_observation_space)
            elif attr_name == "action_space":
                out.append(self._single_action_space)
            elif attr_name == "metadata":
                out.append({"render_modes": []})
            else:
                raise AttributeError(f"HSVCentroid-v0 sub-envs have no attribute {attr_name!r}")
        return out

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        idx = self._indices(indices)
        if attr_name in CONFIG_KEYS:
            if sorted(set(idx)) != list(range(self.num_envs)):
                raise InvalidInputError(
                    f"{attr_name}: the sub-envs share one configuration; set it for all of them"
                )
            kwargs, steps = dict(self._kwargs), self._max_steps
            if attr_name == "max_episode_steps":
                steps = value
            else:
                kwargs[attr_name] = value
            # Validated exactly as the constructor does; a bad value raises and changes nothing.
            probe = _core.EnvBatch(kwargs, 1, 0, steps, "SameStep")
            if probe.obs_dim != self._core.obs_dim:
                raise InvalidInputError(
                    f"{attr_name}: would change the observation space from "
                    f"({self._core.obs_dim},) to ({probe.obs_dim},), which a model built on this "
                    "VecEnv cannot take; create a new HSVVecEnv instead"
                )
            self._kwargs, self._max_steps = kwargs, steps
            self._rebuild = True
            return
        if attr_name in ("scenario", "render_mode", "observation_space", "action_space"):
            raise InvalidInputError(f"{attr_name}: cannot be set on HSVVecEnv")
        for i in idx:
            self._extra[i][attr_name] = value

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        idx = self._indices(indices)
        arity = {"scenario": 0, "get_wrapper_attr": 1, "has_wrapper_attr": 1,
                 "set_wrapper_attr": 2, "render": 0, "set_conditions": 1}  # fmt: skip
        if method_name in arity and (len(method_args) != arity[method_name] or method_kwargs):
            raise InvalidInputError(
                f"env_method: {method_name} takes {arity[method_name]} positional argument(s), "
                f"got {len(method_args)}"
                + (f" and keywords {sorted(method_kwargs)}" if method_kwargs else "")
            )
        if method_name in (
            "get_wrapper_attr",
            "has_wrapper_attr",
            "set_wrapper_attr",
        ) and not isinstance(method_args[0], str):
            raise InvalidInputError(f"env_method: {method_name}'s attribute name must be a str")
        if method_name == "scenario":
            return self._scenarios(idx)
        if method_name == "set_conditions":
            if sorted(set(idx)) != list(range(self.num_envs)):
                raise InvalidInputError(
                    "conditions: the sub-envs share one configuration; set it for all of them"
                )
            self.set_conditions(method_args[0])
            return [None] * len(idx)
        if method_name == "get_wrapper_attr":
            return self.get_attr(method_args[0], indices=idx)
        if method_name == "has_wrapper_attr":
            out = []
            for i in idx:
                try:
                    self.get_attr(method_args[0], indices=[i])
                    out.append(True)
                except AttributeError:
                    out.append(False)
            return out
        if method_name == "set_wrapper_attr":
            name, value = method_args[0], method_args[1]
            self.set_attr(name, value, indices=idx)
            return [None] * len(idx)
        if method_name == "render":
            return [None] * len(idx)
        raise AttributeError(
            f"HSVVecEnv: unsupported env method {method_name!r} (supported: scenario, "
            "set_conditions, get_wrapper_attr, has_wrapper_attr, set_wrapper_attr, render)"
        )

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False] * len(self._indices(indices))

    # -- extras --------------------------------------------------------------------------------
    def scenario(self, i: int) -> dict[str, Any]:
        """The resolved scenario of sub-env ``i`` (nested options)."""
        return self._scenarios(self._indices(i))[0]

    def set_conditions(self, conditions: str | dict[str, Any]) -> None:
        """Sets the condition set of the later episodes (for a curriculum): a name or a custom
        dict, as the ``conditions`` keyword (docs/env.md "Custom training distributions").

        It takes effect at each sub-env's next autoreset or [`reset`][hsv_env.sb3.HSVVecEnv.reset] (options naming no
        ``conditions``), without rebuilding the batch: the running episodes and the generators
        are unchanged, so an episode drawn after the change is a function of the seed, the
        number of episodes the sub-env drew since seeding and the new set. A bad value raises
        [`InvalidInputError`][hsv_env.errors.InvalidInputError] and changes nothing. ``get_attr("conditions")``
        then returns the new set.
        """
        self._core.set_conditions(conditions)
        self._kwargs["conditions"] = self._core.conditions()

    def true_rate_errors(self) -> np.ndarray:
        """The TRUE rate errors ω − ω_ref (rad/s, (n, 3)) of each sub-env's last step (of the
        final step for a sub-env whose episode ended in it), privileged: for a critic only."""
        return self._core.rate_errors()

    @property
    def env_kwargs(self) -> Mapping[str, Any]:
        """The constructor keywords in effect (after ``set_attr``)."""
        return dict(self._kwargs)

    def __getstate__(self) -> dict[str, Any]:
        raise TypeError("HSVVecEnv cannot be pickled; pickle its arguments instead")


__all__ = ["HSVVecEnv", "CONFIG_KEYS", "TERMINATION_REASONS"]
