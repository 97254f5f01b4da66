"""Step the native vector env and the SB3 adapter, both on the Rust batch.

python examples/vector_env.py [--envs 16] [--steps 100]
"""

import argparse

import gymnasium as gym
import numpy as np

import hsv_env  # noqa: F401  (registers HSVCentroid-v0)
from hsv_env.sb3 import HSVVecEnv

p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.splitlines()[0])
p.add_argument("--envs", type=int, default=16, help="sub-environments (default: 16)")
p.add_argument("--steps", type=int, default=100, help="steps (default: 100)")
a = p.parse_args()

# Gymnasium's vector API: sub-env i flies what gym.make(...).reset(seed=0 + i) flies
venv = gym.make_vec("HSVCentroid-v0", num_envs=a.envs)
obs, infos = venv.reset(seed=0)
rng = np.random.default_rng(0)
for _ in range(a.steps):
    obs, rewards, terminated, truncated, infos = venv.step(
        rng.uniform(-0.1, 0.1, (a.envs, 3)).astype(np.float32)
    )
print(f"gym vector env: {a.envs} sub-envs, obs {obs.shape}, mean reward {rewards.mean():.3f}")
venv.close()

# Stable-Baselines3's VecEnv interface on the same batch (same-step reset)
sb3_env = HSVVecEnv(a.envs, seed=0, severity="moderate")
obs = sb3_env.reset()
for _ in range(a.steps):
    obs, rewards, dones, infos = sb3_env.step(np.zeros((a.envs, 3), dtype=np.float32))
print(
    f"SB3 VecEnv: {sb3_env.num_envs} sub-envs, obs {obs.shape}, episodes ended: {int(dones.sum())}"
)
