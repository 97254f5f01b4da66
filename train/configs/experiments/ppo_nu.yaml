# Experiment: the `ppo` configuration with its action in angular-acceleration space. The policy
# outputs a normalised ν; the env receives clip(G⁻¹ (ν ⊙ ν_max − f) / 20°, −1, 1) with (f, G)
# the nominal rate model at the observation, the model the sliding-mode baselines invert
# (hsv_env.inversion, docs/controllers.md "Angular-acceleration actions"; ν_max =
# _core.NU_MAX_RAD_S2 = (1.0, 0.5, 0.25) rad/s²). Trains on the Rust batch. Result:
# docs/learned.md.
# Command: python -m hsv_env.train --config train/configs/experiments/ppo_nu.yaml --seed S --out runs/ppo_nu_sS
extends: ../ppo.yaml
action: {space: nu}
