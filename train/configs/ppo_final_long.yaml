# Lever trial: the shipped configuration trained longer (14M steps).
seed: 0
frame_stack: 4
total_timesteps: 14000000
num_envs: 16
torch_threads: 1
env:
  # one policy over mild..severe: the severity of each episode is drawn with these weights
  severity_weights: {nominal: 0.1, mild: 0.3, moderate: 0.3, severe: 0.3}
  reward_weights: {tracking: 1.0, effort: 0.05, variation: 0.2, termination: 50.0, fine_error_scale: 0.2}
vec_normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.99}
ppo:
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
policy:
  net_arch: [128, 128]
  log_std_init: -2.0
  activation: tanh
eval:
  freq_steps: 400000
  per_severity: 4       # validation slice: the first k episodes of each severity of the public suite
checkpoint_freq_steps: 2000000
