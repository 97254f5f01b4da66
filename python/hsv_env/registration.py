"""Registration of ``HSVCentroid-v0`` with Gymnasium."""

from __future__ import annotations

import gymnasium as gym

from . import _core

ENV_ID = "HSVCentroid-v0"


def register() -> None:
    if ENV_ID in gym.registry:
        return
    gym.register(
        id=ENV_ID,
        entry_point="hsv_env.envs:HSVCentroidEnv",
        vector_entry_point="hsv_env.vector:HSVCentroidVectorEnv",
        max_episode_steps=_core.MAX_EPISODE_STEPS,
    )
