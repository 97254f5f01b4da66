# The shipped `attitude_student` policy: a student with no model-based controller inside that
# flies the angles of the attitude task (HSVCentroidAttitude-v0, docs/attitude.md) directly,
# distilled from the oracle by DAgger (`algorithm: dagger`, python/hsv_env/train/distill.py): the
# `student` recipe (the error features, read on the attitude task from its angle-error entries,
# the 4-frame history, a 256x256 tanh actor, 4 iterations of 48 000 labelled steps) on
# `task: attitude` under `conditions: realistic`. The oracle plans on the angle objective and on
# the true plant of every sub-env of the training batch, and labels each visited state; the
# student sees the observation only. Validation: 8 episodes per severity drawn from the training
# distribution (tuning seeds 900000+); the best iteration of each seed, the median seed by
# validation score ships (docs/attitude.md).
# Command: python -m hsv_env.train --config train/configs/attitude_student.yaml --seed S --out runs/attitude_student_sS
extends: student.yaml
env:
  task: attitude
