"""Score a policy from another stack (CleanRL, rl-zoo3, your own SB3 model) on the benchmark.

    python examples/score_policy.py [--per-severity 2]

Any callable ``policy(obs) -> action`` is scored by the benchmark's runner; a callable that takes
a batch of observations, shape (n, 25), and says so with ``stateless = True`` flies every
episode in lockstep on the Rust batch. Here a small linear law on the rate error stands in for
your network: replace ``policy`` with ``lambda obs: model.predict(obs, deterministic=True)[0]``
for an SB3 model (apply its observation normalisation or frame stack inside the callable).
"""

import argparse

import numpy as np

from hsv_env import evaluation as ev
from hsv_env.observation import decode_observation

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--per-severity", type=int, default=2, help="episodes per severity (default: 2)")
a = p.parse_args()


def policy(obs: np.ndarray) -> np.ndarray:
    """Rate-error feedback, batched: obs (n, 25) -> actions (n, 3) in [-1, 1]."""
    e = decode_observation(obs)["rate_error"]  # rad/s, shape (n, 3)
    return np.clip(-np.asarray(e) * np.array([2.0, 8.0, 4.0]), -1.0, 1.0)


policy.stateless = True  # no state between steps: batch it

suite = ev.select(ev.load_suite("public"), per_severity=a.per_severity)  # the benchmark's episodes
results = ev.run_suite(policy, suite)
print(ev.to_markdown(ev.summarize(results, "my policy")))
