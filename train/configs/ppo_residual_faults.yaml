# The shipped `ppo_residual_faults` policy: the residual design of ppo_residual.yaml (PPO over
# TSMC+SMDO with its realistic gains pinned, k = 0.15, low-pass 0.3; TSMC+SMDO is the best
# non-oracle baseline of the `faults` suite on every fault kind) trained on HSVCentroidFaults-v0:
# its fault distribution (`_core.FAULTS_ENV_KWARGS`: none 10 %, effectiveness 30 %, rate_limit
# 30 %; delays of 0-1 control steps; shift severities mild, moderate, severe), the realistic
# sensors, and a 4-frame observation history (the recent actions and deflections show the lag
# and the lost effectiveness). Validation: 8 episodes per severity drawn from that distribution
# (tuning seeds 900000+). Shipped: 10 M steps, seeds 0, 1, 2 (22-23 min each on a 2-core Intel
# Xeon, two at a time); the median seed by validation score ships (docs/learned.md).
# Command: python -m hsv_env.train --config train/configs/ppo_residual_faults.yaml --seed S --out runs/ppo_residual_faults_sS
extends: ppo_residual.yaml
env_id: HSVCentroidFaults-v0
env:
  severity_weights: null  # the faults env's (mild, moderate, severe)
frame_stack: 4
eval: {per_severity: 8}
