# Experiment, not shipped: the `ppo` configuration with a longer discount horizon, gamma 0.995 in PPO
# and in VecNormalize (200 control steps, 2 s, instead of 1 s), aimed at beta departures that build
# over seconds. Result (docs/learned.md): success unchanged within seed noise, precision worse.
# Command: python -m hsv_env.train --config train/configs/experiments/ppo_gamma995.yaml --seed S --out runs/ppo_gamma995_sS
extends: ../ppo.yaml
vec_normalize: {gamma: 0.995}
ppo: {gamma: 0.995}
