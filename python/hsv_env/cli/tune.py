"""``hsv-env tune``: a training sweep on Ray Tune, the command :func:`hsv_env.train.tune.main`."""

from ..train.tune import main

__all__ = ["main"]
