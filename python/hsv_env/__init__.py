"""hsv_env: a hypersonic vehicle with centroid shift, as a Gymnasium environment.

``import hsv_env`` registers ``HSVCentroid-v0`` and ``HSVCentroidFaults-v0`` (the same task with
the actuator faults and transport delay of docs/benchmark.md §3.2):

>>> import gymnasium as gym
>>> import hsv_env
>>> env = gym.make("HSVCentroid-v0", severity="severe")
>>> obs, info = env.reset(seed=0)
>>> obs.shape, obs.dtype.name
((25,), 'float32')
"""

from __future__ import annotations

from . import _core
from .envs import HSVCentroidEnv
from .errors import HSVError, InternalError, InvalidInputError, NumericalError
from .observation import OBS_DIM, OBS_DIM_PRIVILEGED, decode_observation, encode_observation
from .open_loop import zero_input_response
from .registration import ENV_ID, FAULTS_ENV_ID, register
from .simulator import Simulator
from .vector import HSVCentroidVectorEnv

__version__: str = _core.__version__


def _check_environment() -> None:
    """Says so (a ``RuntimeWarning``) when ``HSV_ENV_SIMD`` (a valid name) or ``HSV_ENV_THREADS``
    cannot be honoured as written, instead of ignoring it without a word."""
    import os
    import warnings

    simd = os.environ.get("HSV_ENV_SIMD")
    # an unknown name already failed the import of _core (InvalidInputError)
    if simd and simd != _core.SIMD_PATH:
        warnings.warn(f"HSV_ENV_SIMD={simd!r} is not available on this CPU; the lanes take "
                      f"{_core.SIMD_PATH!r}", RuntimeWarning, stacklevel=3)  # fmt: skip
    threads = os.environ.get("HSV_ENV_THREADS")
    if threads is not None:
        try:
            n = int(threads)
        except ValueError:
            n = 0
        if n <= 0:
            warnings.warn(f"HSV_ENV_THREADS={threads!r} is not a positive integer; ignored "
                          f"({_core.BATCH_THREADS} threads)", RuntimeWarning, stacklevel=3)  # fmt: skip
        elif n > _core.BATCH_THREADS:
            warnings.warn(f"HSV_ENV_THREADS={n} exceeds the {_core.BATCH_THREADS} CPUs available; "
                          f"the batch pool has {_core.BATCH_THREADS} threads", RuntimeWarning,
                          stacklevel=3)  # fmt: skip


_check_environment()
register()


_SUBMODULES = ("controllers", "evaluation", "policies", "sb3", "envs", "vector", "open_loop")


def __getattr__(name: str):  # the heavier submodules, imported when first named
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'hsv_env' has no attribute {name!r}")


__all__ = [
    "ENV_ID",
    "FAULTS_ENV_ID",
    "HSVError",
    "InternalError",
    "InvalidInputError",
    "NumericalError",
    "OBS_DIM",
    "OBS_DIM_PRIVILEGED",
    "Simulator",
    "decode_observation",
    "encode_observation",
    "zero_input_response",
    "HSVCentroidEnv",
    "HSVCentroidVectorEnv",
]
