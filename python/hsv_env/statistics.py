"""The suite statistics, by the name the README and the docs use: the module is
[`hsv_env.analysis.statistics`][hsv_env.analysis.statistics], whose public names this one
re-exports (``hsv_env.statistics.markdown`` is ``hsv_env.analysis.statistics.markdown``)."""

from .analysis.statistics import *  # noqa: F403
