# Archived lever of PPO v0: a wider net (256x256), an annealed learning rate, fine-error scale 0.25.
# Conditions pinned: ideal (the setting it was trained in). Record: docs/results.md.
# Command: python -m hsv_env.train --config train/configs/archive/ppo_long.yaml --seed S --out runs/ppo_long_sS
extends: ppo_v0_baseline.yaml
total_timesteps: 8000000
env:
  reward_weights: {fine_error_scale: 0.25}
ppo: {learning_rate_schedule: linear}
policy:
  net_arch: [256, 256]
eval: {freq_steps: 400000}
checkpoint_freq_steps: 2000000
