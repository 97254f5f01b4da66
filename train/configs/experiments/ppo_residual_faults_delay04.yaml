# The shipped faults residual (ppo_residual_faults.yaml) trained on delays of 0-4 control steps
# (the suite's are 0-1) and without the frame history: the first faults experiment
# (docs/learned.md).
# Command: python -m hsv_env.train --config train/configs/experiments/ppo_residual_faults_delay04.yaml --seed S --out runs/ppo_residual_faults_delay04_sS
extends: ../ppo_residual_faults.yaml
env:
  delay_steps: [0, 4]
frame_stack: 1
