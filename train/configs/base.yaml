# What the shipped configurations share (ppo.yaml, ppo_residual.yaml and, through it, the faults
# and attitude residuals): the training budget and batch, the error features, the training
# distribution (`conditions: realistic`, docs/benchmark.md §2) and its reward, the observation
# and reward normalisation, PPO's settings but the learning rate, the network, validation and
# checkpoints. Each configuration extends it with what makes it itself.
algorithm: ppo
seed: 0
total_timesteps: 10000000
num_envs: 16
torch_threads: 1
features: {fine_error: true, fine_error_scale: 0.1, integral: true, integral_tau: 2.0, integral_scale: 0.1}
env:
  severity_weights: {nominal: 0.1, mild: 0.3, moderate: 0.3, severe: 0.3}
  conditions: realistic
  reward_weights: {tracking: 1.0, effort: 0.05, variation: 0.2, termination: 50.0, fine_error_scale: 0.05}
vec_normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.99}
ppo: {n_steps: 256, batch_size: 1024, n_epochs: 5, gamma: 0.99, gae_lambda: 0.95, clip_range: 0.2,
  ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5}
policy:
  net_arch: [128, 128]
  activation: tanh
eval: {freq_steps: 500000, per_severity: 4}
checkpoint_freq_steps: 1000000
