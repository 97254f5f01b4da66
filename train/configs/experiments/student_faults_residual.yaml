# `student_faults` as a residual of authority k = 0.5 over TSMC+SMDO (its realistic gains pinned,
# no low-pass; the label is (a* - base)/k clipped to [-1, 1]) instead of a policy with no base,
# 3 seeds (docs/learned.md, "Distilling the oracle"; not shipped).
# Command: python -m hsv_env.train --config train/configs/experiments/student_faults_residual.yaml --seed S --out runs/student_faults_residual_sS
extends: ../student_faults.yaml
residual: {base: tsmc_smdo, k: 0.5, filter: 1.0}
features: {base_action: true}
policy: {zero_init_head: true}
