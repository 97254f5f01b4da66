# The shipped `ppo` policy (python/hsv_env/policies/ppo_hsvcentroid_v0.*): PPO with no base
# controller, error features (fine-resolution rate error, leaky integral of the error), a 4-frame
# history, a sharp fine-error reward (0.05 deg/s) and an action-rate penalty, trained under
# `conditions: realistic` (docs/benchmark.md §2). Shipped: 10 M steps, seeds 0, 1, 2 (14-18 min
# each on a 2-core Intel Xeon, two at a time), the best validation checkpoint of each (validation:
# 4 episodes per severity drawn from the training distribution, seeds 900000+); the median seed
# by validation score (0) ships.
# Command: python -m hsv_env.train --config train/configs/ppo.yaml --seed S --out runs/ppo_sS
extends: base.yaml
frame_stack: 4
penalty: {size: 0.0, rate: 0.5}
ppo: {learning_rate: 0.0003}
policy: {log_std_init: -2.0}
