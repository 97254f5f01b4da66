# The shipped `student_faults` policy: a student distilled from the oracle (docs/benchmark.md §4)
# by DAgger (`algorithm: dagger`, python/hsv_env/train/distill.py), a residual of authority
# k = 0.5 over TSMC+SMDO with its realistic gains pinned, no low-pass, trained on
# HSVCentroidFaults-v0 (its faults, delays of 0-4 steps, shift severities mild, moderate,
# severe), the realistic sensors and a 4-frame observation history. The oracle plans on the true
# plant of every sub-env of the training batch and labels each visited state; the student sees
# the observation only. Validation: 8 episodes per severity drawn from that distribution
# (tuning seeds 900000+); the best iteration of each seed, the median seed by validation score
# ships (docs/learned.md).
# Command: python -m hsv_env.train --config train/configs/student_faults.yaml --seed S --out runs/student_faults_sS
extends: ppo_residual_faults.yaml
algorithm: dagger
total_timesteps: 192000
residual: {base: tsmc_smdo, k: 0.5, filter: 1.0}
penalty: null
policy: {net_arch: [256, 256], activation: tanh, log_std_init: -2.0, zero_init_head: true}
distill: {iterations: 4, beta_decay: 0.5, epochs: 40, batch_size: 1024, learning_rate: 0.001}
eval: {freq_steps: 0, per_severity: 8}
checkpoint_freq_steps: 0
