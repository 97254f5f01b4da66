# Experiment, not shipped: the `ppo` configuration with an asymmetric actor-critic. The critic also
# sees the true shift and the true rate error (features.privileged, env observe_shift), the actor
# exactly what `ppo` sees (hsv_env.policies.asymmetric masks the privileged block out of its input).
# Result (docs/learned.md): within the seed-to-seed noise of `ppo`.
# Command: python -m hsv_env.train --config train/configs/experiments/ppo_asymmetric.yaml --seed S --out runs/ppo_asymmetric_sS
extends: ../ppo.yaml
features: {privileged: true}
env: {observe_shift: true}
