# Experiment, not shipped: the `ppo` configuration with the thin-air corner oversampled: a third of
# the training episodes start at h0 ~ U(38, 42) km (reset option initial.altitude), so half of
# them start there instead of a quarter. Trains on SB3's DummyVecEnv of gym.make envs; validation
# and evaluation draw from the unmodified corridor. Result (docs/learned.md): a third fewer
# failures, not zero.
# Command: python -m hsv_env.train --config train/configs/experiments/ppo_thin_air.yaml --seed S --out runs/ppo_thin_air_sS
extends: ../ppo.yaml
oversample:
  altitude: [38000.0, 42000.0]
  fraction: 0.3333333333
