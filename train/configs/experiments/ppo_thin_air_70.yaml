# Experiment, not shipped: ppo_thin_air.yaml oversampling harder (60 % of the starts drawn in
# 38-42 km, so 70 % start there). Result (docs/learned.md): the failures move to the thick-air end.
# Command: python -m hsv_env.train --config train/configs/experiments/ppo_thin_air_70.yaml --seed S --out runs/ppo_thin_air_70_sS
extends: ppo_thin_air.yaml
oversample: {fraction: 0.6}
