# Archived: the baseline of PPO v0 (version 0.1), MLP 128x128, VecNormalize, variation penalty 0.2.
# Trained at the paper's point, which is `conditions: ideal` today (pinned here, so the file
# reproduces that setting). Record: docs/results.md, "PPO v0, retired".
# Command: python -m hsv_env.train --config train/configs/archive/ppo_v0_baseline.yaml --seed S --out runs/ppo_v0_baseline_sS
seed: 0
total_timesteps: 3000000
num_envs: 16
torch_threads: 1
env:
  severity_weights: {nominal: 0.1, mild: 0.3, moderate: 0.3, severe: 0.3}
  reward_weights: {tracking: 1.0, effort: 0.05, variation: 0.2, termination: 50.0}
  conditions: ideal
vec_normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.99}
ppo: {learning_rate: 0.0003, n_steps: 256, batch_size: 1024, n_epochs: 5, gamma: 0.99, gae_lambda: 0.95,
  clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5}
policy:
  net_arch: [128, 128]
  log_std_init: -2.0
  activation: tanh
eval: {freq_steps: 200000, per_severity: 4}
checkpoint_freq_steps: 500000
