"""The first-episode rule of an env that was never seeded (README, "Vector envs and seeds").

An env never seeded is seeded with 0: its first ``reset()`` flies exactly what ``reset(seed=0)``
flies, and its later episodes follow as after ``reset(seed=0)``. Sub-env i of an unseeded vector
env flies what ``reset(seed=i)`` flies.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import hsv_env  # noqa: F401  (registers HSVCentroid-v0)


def test_unseeded_first_episode_is_the_seed_0_episode() -> None:
    fresh = gym.make("HSVCentroid-v0", severity="severe")
    seeded = gym.make("HSVCentroid-v0", severity="severe")
    for k in range(3):
        o1, i1 = fresh.reset()
        o2, i2 = seeded.reset(seed=0) if k == 0 else seeded.reset()
        assert np.array_equal(o1, o2) and i1["scenario"] == i2["scenario"], k
    other = gym.make("HSVCentroid-v0", severity="severe")
    assert (
        other.reset(seed=1)[1]["scenario"]
        != gym.make("HSVCentroid-v0", severity="severe").reset()[1]["scenario"]
    )


def test_unseeded_vector_sub_env_i_is_seed_i() -> None:
    venv = gym.make_vec("HSVCentroid-v0", num_envs=3, severity="severe")
    _, info = venv.reset()
    for i in range(3):
        single = gym.make("HSVCentroid-v0", severity="severe").reset(seed=i)[1]["scenario"]
        assert info["scenario"][i] == single
