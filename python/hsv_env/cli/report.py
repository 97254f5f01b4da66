"""``hsv-env report``: learned runs against the baselines, the command :func:`hsv_env.train.report.main`."""

from ..train.report import main

__all__ = ["main"]
