"""Training learned controllers of HSVCentroid-v0 (needs the ``train`` extra: SB3 and torch).

- [`hsv_env.train.config`][hsv_env.train.config]: the typed training configuration (``extends:`` resolved, every
  key checked);
- [`hsv_env.train.ppo`][hsv_env.train.ppo]: one training run (PPO or SAC, optionally a residual over a
  sliding-mode controller); the command is ``python -m hsv_env.train``;
- [`hsv_env.train.sweep`][hsv_env.train.sweep]: sweeps of a grid on Ray Tune; ``python -m hsv_env.train.tune``;
- the commands ``python -m hsv_env.train.report`` (trained runs against the baselines) and
  ``python -m hsv_env.train.gains`` (the sliding-mode gain presets on the tuning split) live in
  [`hsv_env.cli`][hsv_env.cli], like every command.

The configurations live in the repository's ``train/configs`` (``train/README.md`` lists them).
"""

from .config import TrainConfig, load_config

__all__ = ["TrainConfig", "load_config"]
