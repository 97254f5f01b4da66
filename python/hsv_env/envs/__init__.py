"""The Gymnasium environments, one module per task: ``HSVCentroid-v0`` and
``HSVCentroidFaults-v0`` (the rate task, ``hsv_env.envs.rate``) and ``HSVCentroidAttitude-v0``
(the attitude task, ``hsv_env.envs.attitude``). Their ids are registered by
``hsv_env.registration``; the native vector envs are in ``hsv_env.vector``."""

from .attitude import HSVCentroidAttitudeEnv
from .rate import RENDER_HISTORY_LIMIT, HSVCentroidEnv

__all__ = ["RENDER_HISTORY_LIMIT", "HSVCentroidAttitudeEnv", "HSVCentroidEnv"]
