# ppo_thin_air.yaml with the thin-air corner oversampled harder (issue 11's exploration lever, its
# dose-response): 60 % of the training episodes start at h0 ~ U(38, 42) km, so 70 % of them start
# there (ppo_thin_air.yaml: 50 %; the plain corridor: 25 %). Everything else is ppo_thin_air.yaml's.
#   python train/train_ppo.py --config train/configs/ppo_thin_air_70.yaml --seed S --out runs/ppo_thin70_sS
oversample: {altitude: [38000.0, 42000.0], fraction: 0.6}
algorithm: ppo
seed: 0
total_timesteps: 10000000
num_envs: 16
torch_threads: 1
frame_stack: 4
features: {fine_error: true, fine_error_scale: 0.1, integral: true, integral_tau: 2.0, integral_scale: 0.1}
penalty: {size: 0.0, rate: 0.5}
env: &env
  severity_weights: {nominal: 0.1, mild: 0.3, moderate: 0.3, severe: 0.3}
  conditions: realistic   # benchmark v2 §2: corridor, model error, sensors
  reward_weights: {tracking: 1.0, effort: 0.05, variation: 0.2, termination: 50.0, fine_error_scale: 0.05}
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
  freq_steps: 500000
  per_severity: 4
checkpoint_freq_steps: 1000000
