# Quick start: the `ppo_residual` configuration (residual PPO over TSMC+SMDO, its head starting at
# zero, so that the untrained policy is its base and flies from the first step) for a budget of a
# few CPU minutes: 3.4 M steps, a validation every 0.5 M. What it gives at that budget, and the
# command that measured it: train/README.md and the README's "Training your own policy".
# Command: python -m hsv_env.train --config train/configs/quickstart.yaml --out runs/mine
extends: ppo_residual.yaml
total_timesteps: 3400000
eval: {freq_steps: 500000}
checkpoint_freq_steps: 0
