# Archived lever of PPO v0: its configuration trained on to 14 M steps (not shipped: one severe failure).
# Conditions pinned: ideal (the setting it was trained in). Record: docs/results.md.
# Command: python -m hsv_env.train --config train/configs/archive/ppo_final_long.yaml --seed S --out runs/ppo_final_long_sS
extends: ppo_v0_baseline.yaml
frame_stack: 4
total_timesteps: 14000000
env:
  reward_weights: {fine_error_scale: 0.2}
eval: {freq_steps: 400000}
checkpoint_freq_steps: 2000000
