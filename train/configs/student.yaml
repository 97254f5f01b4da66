# The shipped `student` policy: a student with no model-based controller inside, distilled from
# the oracle (docs/benchmark.md §4) by DAgger (`algorithm: dagger`,
# python/hsv_env/train/distill.py), with the error features and the 4-frame history of
# ppo.yaml, trained on HSVCentroid-v0 under `conditions: realistic`. The oracle plans on the true
# plant of every sub-env of the training batch and labels each visited state; the student sees
# the observation only. Validation: 8 episodes per severity drawn from the training
# distribution (tuning seeds 900000+); the best iteration of each seed, the median seed by
# validation score ships (docs/learned.md).
# Command: python -m hsv_env.train --config train/configs/student.yaml --seed S --out runs/student_sS
extends: ppo.yaml
algorithm: dagger
total_timesteps: 192000
penalty: null
policy: {net_arch: [256, 256], activation: tanh, log_std_init: -2.0}
distill: {iterations: 4, beta_decay: 0.5, epochs: 40, batch_size: 1024, learning_rate: 0.001}
eval: {freq_steps: 0, per_severity: 8}
checkpoint_freq_steps: 0
