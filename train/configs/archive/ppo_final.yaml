# Archived: PPO v0, the `ppo` of version 0.1 (4-frame history, sharp fine-error reward, 8 M steps).
# Conditions pinned: ideal (the setting it was trained in). Record: docs/results.md.
# Command: python -m hsv_env.train --config train/configs/archive/ppo_final.yaml --seed S --out runs/ppo_final_sS
extends: ppo_v0_baseline.yaml
frame_stack: 4
total_timesteps: 8000000
env:
  reward_weights: {fine_error_scale: 0.2}
eval: {freq_steps: 400000}
checkpoint_freq_steps: 2000000
