# Experiment: the `ppo_residual` configuration with a 10x larger size penalty on the residual,
# -0.5*mean(pi^2) instead of -0.05*mean(pi^2), so that the correction stays at zero wherever it
# does not pay for itself in tracking (aimed at nominal flight, where the shipped residual is
# worse than its base). A short run: 5 M steps, validation every 0.25 M, 1 seed. Result: docs/learned.md.
# Command: nice python -m hsv_env.train --config train/configs/experiments/ppo_residual_size_penalty.yaml --seed 0 --out runs/ppo_residual_size_s0
extends: ../ppo_residual.yaml
total_timesteps: 5000000
penalty: {size: 0.5}
eval: {freq_steps: 250000}
