"""``hsv-env train``: one training run, the command :func:`hsv_env.train.ppo.main`."""

from ..train.ppo import main

__all__ = ["main"]
