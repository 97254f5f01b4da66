# The shipped `attitude_residual` policy: residual PPO over the best two-loop baseline of the
# attitude task (docs/attitude.md), INDI two-loop with the proportional outer law (`attitude_p:indi`, its realistic preset): action =
# clip(base(obs) + k·r), r a low-pass of π, π's head starting at zero (the untrained policy is
# its base), on HSVCentroidAttitude-v0 (`task: attitude`, 20 s episodes), realistic conditions.
# A short budget: 1.5 M steps per seed (about 3.3 CPU-minutes of the training process each on a
# 2-core AMD EPYC), seeds 0, 1, 2; validation: 2 episodes per severity from the training
# distribution, seeds 900000+; the median seed by validation score ships.
# Command: python -m hsv_env.train --config train/configs/attitude_residual.yaml --seed S --out runs/attitude_residual_sS
extends: ppo_residual.yaml
total_timesteps: 1500000
residual: {base: "attitude_p:indi", k: 0.15, filter: 0.3}
env:
  task: attitude
eval: {freq_steps: 500000, per_severity: 2}
checkpoint_freq_steps: 500000
