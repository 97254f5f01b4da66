# PPO without a base on HSVCentroidFaults-v0: the angular-acceleration policy (ppo_nu.yaml, a
# 4-frame history) trained on the faults env's distribution (`_core.FAULTS_ENV_KWARGS`: its fault
# kinds, delays of 0-1 control steps, shift severities mild, moderate, severe) and the realistic
# sensors. Validation: 8 episodes per severity drawn from that distribution.
# Command: python -m hsv_env.train --config train/configs/experiments/ppo_nu_faults.yaml --seed S --out runs/ppo_nu_faults_sS
extends: ppo_nu.yaml
env_id: HSVCentroidFaults-v0
env:
  severity_weights: null  # the faults env's (mild, moderate, severe)
eval: {per_severity: 8}
