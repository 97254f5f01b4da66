"""``HSVCentroidVectorEnv``: the native vector env of HSVCentroid-v0 on the Rust batch.

Sub-env i is an ordinary HSVCentroid-v0 env whose generator is seeded with ``seed + i`` at
``reset(seed=seed)`` (and with ``i`` if no seed was ever given); an autoreset draws the next
scenario from that sub-env's generator exactly as ``env.reset()`` without a seed does on a single
env. Hence sub-env i flies exactly what ``gym.make("HSVCentroid-v0").reset(seed=seed + i)``
flies. The batch steps in Rust on all cores with the GIL released; ``info`` is a dict of arrays.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.error import ClosedEnvironmentError
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core
from .errors import InvalidInputError
from .observation import OBS_BOUND

TERMINATION_REASONS: tuple[str, ...] = tuple(_core.TERMINATION_REASONS)
#: ``TERMINATION_REASONS`` then ``None``, as an object array indexed by a termination code (−1: None).
_REASON_OF_CODE = np.array([*TERMINATION_REASONS, None], dtype=object)
_REASON_OF_CODE.flags.writeable = False


def _seed_arg(seed: Any, n: int) -> Any:
    """An int seed as is (the core checks it); a list must be consecutive (seed + i)."""
    if isinstance(seed, (list, tuple)):
        if len(seed) != n:
            raise InvalidInputError(f"seed: expected {n} seeds, got {len(seed)}")
        first = seed[0]
        if not all(isinstance(s, int) and not isinstance(s, bool) for s in seed) or list(seed) != [
            first + i for i in range(n)
        ]:
            raise InvalidInputError(
                "seed: a list must be consecutive integers (seed + i for sub-env i), "
                "which is the documented derivation; pass an int instead"
            )
        return first
    return seed


class HSVCentroidVectorEnv(VectorEnv):
    """``num_envs`` HSVCentroid-v0 envs stepped together in Rust.

    Arguments are those of [`HSVCentroidEnv`][hsv_env.envs.HSVCentroidEnv] plus ``num_envs``,
    ``max_episode_steps`` (default ``MAX_EPISODE_STEPS`` = 1000: the vector env truncates itself;
    at most ``MAX_EPISODE_STEPS_LIMIT``), ``num_envs`` (at most ``MAX_BATCH_SIZE``) and
    ``autoreset_mode``
    (``AutoresetMode.NEXT_STEP`` (default) or ``AutoresetMode.SAME_STEP``; in SAME_STEP the final
    observation is ``info["final_obs"]`` with mask ``info["_final_obs"]``).

    With ``info="minimal"`` a step's ``info`` holds only ``termination_reason`` (with its mask)
    when a sub-env terminated and, in SAME_STEP, ``final_obs``: an empty dict on most steps,
    for throughput; ``reset``'s info is the full one either way.
    """

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int = _core.MAX_EPISODE_STEPS,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        if render_mode is not None:
            raise InvalidInputError("render_mode: the vector env does not render; use a single env")
        if isinstance(autoreset_mode, AutoresetMode):
            mode_name = autoreset_mode.value
        elif isinstance(autoreset_mode, str) and autoreset_mode in _core.AUTORESET_MODES:
            mode_name = autoreset_mode
        else:
            raise InvalidInputError(
                f"autoreset_mode: {autoreset_mode!r} is not one of "
                f"{', '.join(f'AutoresetMode.{AutoresetMode(m).name}' for m in _core.AUTORESET_MODES)} "
                f"(or their values {', '.join(_core.AUTORESET_MODES)})"
            )
        # The core validates every argument (num_envs, max_episode_steps, autoreset_mode, kwargs).
        self._core = _core.EnvBatch(kwargs, num_envs, 0, max_episode_steps, mode_name)
        mode = AutoresetMode(mode_name)
        self._kwargs = dict(kwargs)
        self._max_steps = max_episode_steps
        self.num_envs = self._core.num_envs
        self.render_mode = None
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        dim = self._core.obs_dim
        self.single_observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (dim,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._mode = mode
        # info="minimal": a step's info holds only what reports an episode's end
        self._minimal = self._core.info_level == "minimal"

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if self.closed:
            raise ClosedEnvironmentError(
                "HSVCentroidVectorEnv: the env is closed; create a new one"
            )
        s = _seed_arg(seed, self.num_envs)
        obs = self._core.reset(s, options)
        if s is not None:
            self._np_random_seed = s
            self._np_random = np.random.default_rng(s)
        info = self._infos()
        scen = np.empty(self.num_envs, dtype=object)
        for i in range(self.num_envs):
            scen[i] = self._core.scenario(i)
        info["scenario"] = scen
        info["_scenario"] = np.ones(self.num_envs, dtype=bool)
        return obs, info

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self.closed:
            raise ClosedEnvironmentError(
                "HSVCentroidVectorEnv: the env is closed; create a new one"
            )
        obs, rewards, terminated, truncated = self._core.step(actions)  # copied by the core
        any_terminated = terminated.any()
        if self._minimal:
            info: dict[str, Any] = {}
            codes = self._core.termination_codes() if any_terminated else None
        else:
            info = self._infos()
            codes = info["termination_code"]
        if any_terminated:
            assert codes is not None
            # one gather: code -1 (no termination) picks the trailing None
            info["termination_reason"] = _REASON_OF_CODE[codes]
            info["_termination_reason"] = (codes >= 0) & terminated
        if self._mode == AutoresetMode.SAME_STEP and (any_terminated or truncated.any()):
            final_obs, has_final = self._core.final_observations()
            info["final_obs"] = final_obs
            info["_final_obs"] = has_final
        return obs, rewards, terminated, truncated, info

    def _infos(self) -> dict[str, Any]:
        # Built in one call by the core, with Gymnasium's masks (``_k`` beside every key ``k``,
        # nested dicts included), each a fresh array.
        return self._core.infos(True)

    def scenario(self, i: int) -> dict[str, Any]:
        """The resolved scenario of sub-env ``i`` (nested options)."""
        return self._core.scenario(i)

    def set_conditions(self, conditions: str | dict[str, Any]) -> None:
        """Sets the condition set of the later episodes (for a curriculum): a name or a custom
        dict, as the ``conditions`` keyword (docs/env.md "Custom training distributions").

        It takes effect at each sub-env's next reset (an autoreset, or `reset`) whose
        options name no ``conditions``; the running episodes are unchanged, and so is each
        sub-env's generator: an episode drawn after the change is a function of the seed, the
        number of episodes the sub-env drew since seeding and the new set. A bad value raises
        [`InvalidInputError`][hsv_env.errors.InvalidInputError] and changes nothing.
        """
        self._core.set_conditions(conditions)
        self._kwargs["conditions"] = self._core.conditions()

    @property
    def conditions(self) -> str | dict[str, Any]:
        """The condition set of the later episodes (a name, or the custom dict)."""
        return self._core.conditions()

    def truth(self) -> np.ndarray:
        """The truth of every sub-env's plant for the coming step, (n, ``TRUTH_DIM``) float64
        (``_core.TRUTH_FIELDS``): the one accessor of the oracle (docs/benchmark.md §4)."""
        return self._core.truth()

    def __getstate__(self) -> dict[str, Any]:
        raise TypeError("HSVCentroidVectorEnv cannot be pickled; pickle its arguments instead")


class HSVCentroidAttitudeVectorEnv(HSVCentroidVectorEnv):
    """``num_envs`` ``HSVCentroidAttitude-v0`` envs stepped together in Rust (docs/attitude.md):
    ``HSVCentroidVectorEnv`` with ``task="attitude"`` and ``max_episode_steps`` =
    ``ATTITUDE_EPISODE_STEPS`` (2000) by default; sub-env i flies exactly what
    ``gym.make("HSVCentroidAttitude-v0").reset(seed=seed + i)`` flies."""

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int = _core.ATTITUDE_EPISODE_STEPS,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        task = kwargs.pop("task", "attitude")
        if task != "attitude":
            raise InvalidInputError(
                f"task: HSVCentroidAttitude-v0 flies the attitude task, got {task!r}"
            )
        super().__init__(
            num_envs, max_episode_steps, autoreset_mode, render_mode, task="attitude", **kwargs
        )
