"""A custom training distribution on the Rust batch: thin air oversampled, then a curriculum step.

python examples/training_distribution.py [--envs 8] [--episodes 3]
"""

import argparse

import numpy as np

from hsv_env.sb3 import HSVVecEnv

p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.splitlines()[0])
p.add_argument("--envs", type=int, default=8, help="sub-environments (default: 8)")
p.add_argument(
    "--episodes", type=int, default=3, help="episodes per sub-env and stage (default: 3)"
)
a = p.parse_args()

STEPS = 20  # a short episode: this example looks at the initial conditions only
# stage 1: three quarters of the episodes start at h0 38-43 km, perfect gyros
thin_air = {
    "altitude": (26000.0, 43000.0),
    "altitude_weights": [(26000.0, 38000.0, 1.0), (38000.0, 43000.0, 3.0)],
    "rate_noise": 0.0,
    "rate_bias": 0.0,
}
venv = HSVVecEnv(a.envs, seed=0, max_episode_steps=STEPS, conditions=thin_air)


def starts(venv: HSVVecEnv) -> np.ndarray:
    """The initial altitudes of the next a.episodes episodes of every sub-env: each sub-env
    finishes its running episode, then draws the next ones at its autoresets."""
    h = []
    for _ in range(a.episodes):
        for _ in range(STEPS):
            venv.step(np.zeros((a.envs, 3), dtype=np.float32))
        h += [venv.reset_infos[i]["scenario"]["initial"]["altitude"] for i in range(a.envs)]
    return np.array(h)


venv.reset()
h = starts(venv)
print(f"stage 1 (thin air weighted 3:1): {np.mean(h >= 38000):.0%} of {h.size} starts at 38-43 km")
# stage 2: the realistic corridor, from each sub-env's next episode on (no rebuild)
venv.env_method("set_conditions", "realistic")
h = starts(venv)
print(f"stage 2 (realistic): {np.mean(h >= 38000):.0%} of {h.size} starts at 38-42 km")
venv.close()
