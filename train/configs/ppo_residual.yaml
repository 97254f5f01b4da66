# The shipped `ppo_residual` policy (python/hsv_env/policies/ppo_residual.*): residual PPO over
# TSMC+SMDO with its realistic gain preset, action = clip(SMC(obs) + k·r), r a low-pass of π,
# π's head starting at zero (the untrained policy is its base), trained under
# `conditions: realistic` (docs/benchmark.md §2). Shipped: 10 M steps, seeds 0, 1, 2 (15-18 min
# each on a 2-core Intel Xeon, two at a time), the best validation checkpoint of each (validation:
# 4 episodes per severity drawn from the training distribution, seeds 900000+); the median seed
# by validation score (0) ships.
# Command: python -m hsv_env.train --config train/configs/ppo_residual.yaml --seed S --out runs/ppo_residual_sS
algorithm: ppo
seed: 0
total_timesteps: 10000000
num_envs: 16
torch_threads: 1
frame_stack: 1
features: {fine_error: true, fine_error_scale: 0.1, integral: true, integral_tau: 2.0, integral_scale: 0.1,
  base_action: true}
residual: {base: tsmc_smdo, k: 0.15, filter: 0.3}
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
eval: {freq_steps: 500000, per_severity: 4}
checkpoint_freq_steps: 1000000
