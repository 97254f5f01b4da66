# The shipped `ppo` configuration (ppo_features.yaml) with a longer discount horizon (issue 11's
# reward/credit lever): gamma 0.99 -> 0.995 in PPO and in VecNormalize's return normalisation, a
# horizon of 1/(1-gamma) = 200 control steps (2 s) instead of 1 s. The PPO failures of the shipped
# policy are beta departures that build over seconds in thin air (h0 > 38 km); with gamma 0.99
# an envelope exit 3 s ahead weighs 0.99^300 = 5 % of one now. Everything else is
# ppo_features.yaml's, the budget included, so the comparison is the lever's.
#   python train/train_ppo.py --config train/configs/ppo_gamma995.yaml --seed S --out runs/ppo_g995_sS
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
vec_normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.995}
ppo:
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.995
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
