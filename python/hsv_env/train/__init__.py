"""Training learned controllers of HSVCentroid-v0 (needs the ``train`` extra: SB3 and torch).

- :mod:`hsv_env.train.config`: the typed training configuration (``extends:`` resolved, every
  key checked);
- :mod:`hsv_env.train.ppo`: one training run, ``python -m hsv_env.train`` (PPO or SAC, optionally
  a residual over a sliding-mode controller);
- :mod:`hsv_env.train.tune`: sweeps of a grid on Ray Tune, ``python -m hsv_env.train.tune``;
- :mod:`hsv_env.train.report`: tables of trained runs against the baselines,
  ``python -m hsv_env.train.report``.

The configurations live in the repository's ``train/configs`` (``train/README.md`` lists them).
"""

from .config import TrainConfig, load_config

__all__ = ["TrainConfig", "load_config"]
