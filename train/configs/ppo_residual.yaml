# The shipped `ppo_residual` policy (python/hsv_env/policies/ppo_residual.*): residual PPO over
# TSMC+SMDO with its realistic gain preset, action = clip(SMC(obs) + k·r), r a low-pass of π,
# π's head starting at zero (the untrained policy is its base), trained under
# `conditions: realistic` (docs/benchmark.md §2). Shipped: 10 M steps, seeds 0, 1, 2 (15-18 min
# each on a 2-core Intel Xeon, two at a time), the best validation checkpoint of each (validation:
# 4 episodes per severity drawn from the training distribution, seeds 900000+); the median seed
# by validation score (0) ships.
# Command: python -m hsv_env.train --config train/configs/ppo_residual.yaml --seed S --out runs/ppo_residual_sS
extends: base.yaml
frame_stack: 1
features: {base_action: true}
residual: {base: tsmc_smdo, k: 0.15, filter: 0.3}
penalty: {size: 0.05, rate: 0.5}
ppo: {learning_rate: 0.0002}
policy: {log_std_init: -1.5, zero_init_head: true}
