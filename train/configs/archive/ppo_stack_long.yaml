# Archived lever of PPO v0: a 4-frame history and longer training (6 M steps).
# Conditions pinned: ideal (the setting it was trained in). Record: docs/results.md.
# Command: python -m hsv_env.train --config train/configs/archive/ppo_stack_long.yaml --seed S --out runs/ppo_stack_long_sS
{extends: ppo_v0_baseline.yaml, frame_stack: 4, total_timesteps: 6000000}
