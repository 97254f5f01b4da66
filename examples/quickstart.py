"""Fly one episode of HSVCentroid-v0 with the TSMC+SMDO controller and print what happened.

python examples/quickstart.py [--steps 1000]
"""

import argparse

import gymnasium as gym
import numpy as np

import hsv_env  # registers HSVCentroid-v0

p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.splitlines()[0])
p.add_argument("--steps", type=int, default=1000, help="steps to fly (default: a whole episode)")
a = p.parse_args()

env = gym.make("HSVCentroid-v0", severity="severe")
obs, info = env.reset(seed=0)
print("scenario:", info["scenario"]["shift"])  # the resolved episode: reset(options=...) replays it

policy = hsv_env.controllers.make("tsmc_smdo")
policy.reset()
errors = []
for _ in range(a.steps):
    obs, reward, terminated, truncated, info = env.step(policy(obs))
    errors.append(info["rate_error"])
    if terminated or truncated:
        break
rms = float(np.degrees(np.sqrt(np.mean(np.sum(np.square(errors), axis=1)))))
print(f"steps flown: {len(errors)}, terminated: {terminated}, RMS rate error: {rms:.3f} deg/s")
print("last rate error (rad/s):", hsv_env.decode_observation(obs)["rate_error"])
