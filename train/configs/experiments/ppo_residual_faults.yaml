# The residual of ppo_residual.yaml (PPO over TSMC+SMDO, the best baseline of the `faults`
# suite on every fault kind) trained on HSVCentroidFaults-v0: its fault distribution
# (`_core.FAULTS_ENV_KWARGS`: none 10 %, effectiveness 30 %, rate_limit 30 %; shift severities
# mild, moderate, severe), the realistic sensors, and delays of 0-4 control steps (the suite's
# are 0-1). Validation: 8 episodes per severity drawn from this distribution (tuning seeds 900000+).
# Command: python -m hsv_env.train --config train/configs/experiments/ppo_residual_faults.yaml --seed S --out runs/ppo_residual_faults_sS
extends: ../ppo_residual.yaml
env_id: HSVCentroidFaults-v0
env:
  severity_weights: null  # the faults env's (mild, moderate, severe)
  delay_steps: [0, 4]
eval: {per_severity: 8}
