# Experiment, not shipped: SAC (SB3) instead of PPO for the `ppo_residual` configuration (the same
# residual over TSMC+SMDO, pipeline, env and validation; off-policy, one gradient step
# per 16 env steps), 1.5 M steps. Result (docs/learned.md): it never improved on its base.
# Command: python -m hsv_env.train --config train/configs/experiments/sac_residual.yaml --seed S --out runs/sac_residual_sS
extends: ../ppo_residual.yaml
algorithm: sac
total_timesteps: 1500000
sac: {learning_rate: 0.0003, buffer_size: 200000, learning_starts: 5000, batch_size: 256, tau: 0.005,
  gamma: 0.99, train_freq: 1, gradient_steps: 1, ent_coef: auto}
policy: {log_std_init: -2.0, activation: relu}
eval: {freq_steps: 250000}
checkpoint_freq_steps: 500000
ppo: null
