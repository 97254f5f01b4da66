"""Score a policy of your own (CleanRL, rl-zoo3, your own SB3 model, a law) against TSMC, paired.

    python examples/score_policy.py [--per-severity 2] [--suite public|faults]

Any callable ``policy(obs) -> action`` is scored by the benchmark's runner on the benchmark's
episodes, paired against TSMC, in one call (``hsv_env.evaluation.compare``). Here the 20-line PI
law of ``rate_damper.py`` stands in for your network, and flies every episode of the default
2 per severity (98.8–99.6 % of all of ``public``): if it does not, the install is broken. For an SB3 model, pass ``lambda obs: model.predict(obs,
deterministic=True)[0]`` (apply its observation normalisation or frame stack inside the
callable; a policy trained here: ``hsv_env.policies.load("runs/mine")``); a callable that takes
a batch of observations, shape (n, 25), and says so with ``stateless = True`` flies every
episode in lockstep on the Rust batch.
"""

import argparse

from rate_damper import RateDamper

from hsv_env import evaluation as ev

p = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
p.add_argument("--per-severity", type=int, default=2, help="episodes per group (default: 2)")
p.add_argument("--suite", default="public", help="suite (default: public; faults: by fault kind)")
a = p.parse_args()

cmp = ev.compare(RateDamper(), a.suite, label="my policy", episodes=a.per_severity)
print(cmp)  # the bench's paired tables: success, IQM, mean, paired Δ, P(better), verdict, excess
mine = cmp.results["my policy"]
print(f"my policy flew {sum(r.success for r in mine)} of {len(mine)} episodes")
