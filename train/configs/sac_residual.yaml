# SAC (SB3) as the second algorithm: residual over TSMC+SMDO with the same pipeline, env and
# validation as train/configs/residual_smdo.yaml (off-policy: one gradient step per 16 env
# steps). 1.5 M steps, seeds 0, 1, 2, each within 30 minutes on 2 cores.
algorithm: sac
seed: 0
total_timesteps: 1500000
num_envs: 16
torch_threads: 1
frame_stack: 1
features: {fine_error: true, fine_error_scale: 0.1, integral: true, integral_tau: 2.0, integral_scale: 0.1, base_action: true}
residual: {base: tsmc_smdo, k: 0.15, filter: 0.3}
penalty: {size: 0.05, rate: 0.5}
env: &env
  severity_weights: {nominal: 0.1, mild: 0.3, moderate: 0.3, severe: 0.3}
  conditions: realistic   # benchmark v2 §2: corridor, model error, sensors
  reward_weights: {tracking: 1.0, effort: 0.05, variation: 0.2, termination: 50.0, fine_error_scale: 0.05}
vec_normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.99}
sac:
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
policy:
  net_arch: [128, 128]
  log_std_init: -2.0
  activation: relu
  zero_init_head: true
eval:
  freq_steps: 250000
  per_severity: 4
checkpoint_freq_steps: 500000
