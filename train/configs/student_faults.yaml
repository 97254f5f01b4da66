# The shipped `student_faults` policy: the `student` design (a policy with no model-based
# controller inside, distilled from the oracle of docs/benchmark.md §4 by DAgger) trained on
# HSVCentroidFaults-v0: its fault distribution (`_core.FAULTS_ENV_KWARGS`: none, effectiveness,
# stuck and rate_limit a quarter each; delays of 0-4 control steps; shift severities mild,
# moderate, severe), the realistic sensors, the error features and a 4-frame observation history.
# The oracle plans on the true plant of every sub-env (the fault and the delay line included) and
# labels each visited state; the student sees the observation only. Validation: 8 episodes per
# severity drawn from that distribution (tuning seeds 900000+); the best iteration of each seed,
# the median seed by validation score ships (docs/learned.md).
# Command: python -m hsv_env.train --config train/configs/student_faults.yaml --seed S --out runs/student_faults_sS
extends: student.yaml
env_id: HSVCentroidFaults-v0
env:
  severity_weights: null  # the faults env's (mild, moderate, severe)
