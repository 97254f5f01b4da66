# Archived lever of PPO v0: a 4-frame observation history.
# Conditions pinned: ideal (the setting it was trained in). Record: docs/results.md.
# Command: python -m hsv_env.train --config train/configs/archive/ppo_stack.yaml --seed S --out runs/ppo_stack_sS
{extends: ppo_v0_baseline.yaml, frame_stack: 4}
