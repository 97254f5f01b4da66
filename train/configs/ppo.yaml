# The shipped `ppo` policy (python/hsv_env/policies/ppo_hsvcentroid_v0.*): PPO with no base
# controller, error features (fine-resolution rate error, leaky integral of the error), a 4-frame
# history, a sharp fine-error reward (0.05 deg/s) and an action-rate penalty, trained under
# `conditions: realistic` (docs/benchmark.md §2). Shipped: 10 M steps, seeds 0, 1, 2 (14-18 min
# each on a 2-core Intel Xeon, two at a time), the best validation checkpoint of each (validation:
# 4 episodes per severity drawn from the training distribution, seeds 900000+); the median seed
# by validation score (0) ships.
# Command: python -m hsv_env.train --config train/configs/ppo.yaml --seed S --out runs/ppo_sS
algorithm: ppo
seed: 0
total_timesteps: 10000000
num_envs: 16
torch_threads: 1
frame_stack: 4
features: {fine_error: true, fine_error_scale: 0.1, integral: true, integral_tau: 2.0, integral_scale: 0.1}
penalty: {size: 0.0, rate: 0.5}
env:
  severity_weights: {nominal: 0.1, mild: 0.3, moderate: 0.3, severe: 0.3}
  conditions: realistic
  reward_weights: {tracking: 1.0, effort: 0.05, variation: 0.2, termination: 50.0, fine_error_scale: 0.05}
vec_normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.99}
ppo: {learning_rate: 0.0003, n_steps: 256, batch_size: 1024, n_epochs: 5, gamma: 0.99, gae_lambda: 0.95,
  clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5}
policy:
  net_arch: [128, 128]
  log_std_init: -2.0
  activation: tanh
eval: {freq_steps: 500000, per_severity: 4}
checkpoint_freq_steps: 1000000
