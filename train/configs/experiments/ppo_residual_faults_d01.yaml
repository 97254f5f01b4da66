# The faults residual (ppo_residual_faults.yaml) trained on the delays of the `faults` suite
# (0-1 control steps, the faults env's default) instead of 0-4, with a 4-frame observation
# history so that the policy sees its recent actions and deflections (the lag and the lost
# effectiveness show there). Validation as in ppo_residual_faults.yaml.
# Command: python -m hsv_env.train --config train/configs/experiments/ppo_residual_faults_d01.yaml --seed S --out runs/ppo_residual_faults_d01_sS
extends: ppo_residual_faults.yaml
env:
  delay_steps: null  # the faults env's (0-1)
frame_stack: 4
