"""Registration of ``HSVCentroid-v0``, ``HSVCentroidFaults-v0`` and ``HSVCentroidAttitude-v0``
with Gymnasium.

``HSVCentroidFaults-v0`` is ``HSVCentroid-v0`` with the actuator faults and transport delay of
docs/benchmark.md §3.2 switched on: its keywords are the core's ``_core.FAULTS_ENV_KWARGS``
(``fault_weights``, ``delay_steps`` and the shift's ``severity_weights``), and any keyword given
to ``gym.make`` overrides them."""

from __future__ import annotations

import gymnasium as gym

from . import _core

ENV_ID = "HSVCentroid-v0"
FAULTS_ENV_ID = "HSVCentroidFaults-v0"
#: The attitude task (docs/attitude.md): the same env core with ``task="attitude"``.
ATTITUDE_ENV_ID = "HSVCentroidAttitude-v0"
#: The keywords that turn ``HSVCentroid-v0`` into ``HSVCentroidFaults-v0`` (from the core).
FAULTS_ENV_KWARGS: dict = dict(_core.FAULTS_ENV_KWARGS)


def register() -> None:
    """Registers every id (once): id, env and vector-env classes, episode length, keywords."""
    specs: tuple[tuple[str, str, str, int, dict], ...] = (
        (ENV_ID, "HSVCentroidEnv", "HSVCentroidVectorEnv", _core.MAX_EPISODE_STEPS, {}),
        (FAULTS_ENV_ID, "HSVCentroidEnv", "HSVCentroidVectorEnv", _core.MAX_EPISODE_STEPS,
         FAULTS_ENV_KWARGS),
        (ATTITUDE_ENV_ID, "HSVCentroidAttitudeEnv", "HSVCentroidAttitudeVectorEnv",
         _core.ATTITUDE_EPISODE_STEPS, {}),
    )  # fmt: skip
    for env_id, env_class, vector_class, steps, kwargs in specs:
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=f"hsv_env.envs:{env_class}",
                vector_entry_point=f"hsv_env.vector:{vector_class}",
                max_episode_steps=steps,
                kwargs=dict(kwargs),
            )
