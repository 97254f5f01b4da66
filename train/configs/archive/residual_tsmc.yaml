# Archived: the residual PPO over TSMC, the `ppo_residual` of version 0.1. That policy trained
# under an approximation of the realistic conditions that the env no longer offers (its metadata
# records those env arguments); this file pins `conditions: realistic`, the nearest setting that
# exists, so it retrains the configuration, not that record. Record: docs/learned.md.
# Command: python -m hsv_env.train --config train/configs/archive/residual_tsmc.yaml --seed S --out runs/residual_tsmc_sS
algorithm: ppo
seed: 0
total_timesteps: 1000000
num_envs: 16
torch_threads: 1
frame_stack: 1
features: {fine_error: true, fine_error_scale: 0.1, integral: true, integral_tau: 2.0, integral_scale: 0.1,
  base_action: true}
residual: {base: tsmc, k: 0.15, filter: 0.3}
penalty: {size: 0.05, rate: 0.5}
env:
  severity_weights: {nominal: 0.1, mild: 0.3, moderate: 0.3, severe: 0.3}
  conditions: realistic
  reward_weights: {tracking: 1.0, effort: 0.05, variation: 0.2, termination: 50.0, fine_error_scale: 0.05}
vec_normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.99}
ppo: {learning_rate: 0.0002, n_steps: 256, batch_size: 1024, n_epochs: 5, gamma: 0.99, gae_lambda: 0.95,
  clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5}
policy:
  net_arch: [128, 128]
  log_std_init: -1.5
  activation: tanh
  zero_init_head: true
eval: {freq_steps: 250000, per_severity: 4}
checkpoint_freq_steps: 500000
