# The angular-acceleration experiment (ppo_nu.yaml) at the full 10 M-step budget of `ppo`, with
# a validation of 8 episodes per severity (32) so that the kept checkpoint reflects the moderate
# and severe shifts; nothing else changes.
# Command: python -m hsv_env.train --config train/configs/experiments/ppo_nu_full.yaml --seed S --out runs/ppo_nu_full_sS
extends: ppo_nu.yaml
eval: {per_severity: 8}
