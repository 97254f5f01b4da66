# Archived lever of PPO v0: a 4-frame history and a sharper fine-error reward (0.2 deg/s).
# Conditions pinned: ideal (the setting it was trained in). Record: docs/results.md.
# Command: python -m hsv_env.train --config train/configs/archive/ppo_stack_sharp.yaml --seed S --out runs/ppo_stack_sharp_sS
extends: ppo_v0_baseline.yaml
frame_stack: 4
env:
  reward_weights: {fine_error_scale: 0.2}
