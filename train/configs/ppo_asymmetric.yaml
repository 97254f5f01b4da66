# The shipped `ppo` configuration (ppo_features.yaml) with an asymmetric actor-critic (issue 11's
# lever): the critic also sees the true shift and the true rate error (features.privileged, the
# env's privileged observation, observe_shift: true), the actor sees exactly what the shipped
# policy sees (python/hsv_env/policies/asymmetric.py masks the privileged block out of its input).
# Everything else, the budget included, is ppo_features.yaml's, so the comparison is the lever's.
#   python train/train_ppo.py --config train/configs/ppo_asymmetric.yaml --seed S --out runs/ppo_asym_sS
algorithm: ppo
seed: 0
total_timesteps: 10000000
num_envs: 16
torch_threads: 1
frame_stack: 4
features: {fine_error: true, fine_error_scale: 0.1, integral: true, integral_tau: 2.0, integral_scale: 0.1, privileged: true}
penalty: {size: 0.0, rate: 0.5}
env: &env
  severity_weights: {nominal: 0.1, mild: 0.3, moderate: 0.3, severe: 0.3}
  conditions: realistic   # benchmark v2 §2: corridor, model error, sensors
  observe_shift: true     # the critic's privileged block reads the true shift from entries 25–27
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
