# %% [markdown]
# # A tour of hsv_env: from `gym.make` to a paired comparison and a fault figure
#
# A jupytext script (`jupytext --to notebook examples/tour.py` makes it a notebook; run as it is
# with `python examples/tour.py [--episodes N] [--out DIR]`; the test suite runs it).

# %%
import argparse

import gymnasium as gym
import numpy as np
from rate_damper import RateDamper  # examples/rate_damper.py: a 20-line PI law of one's own

import hsv_env  # registers HSVCentroid-v0 and HSVCentroidFaults-v0
from hsv_env import evaluation as ev
from hsv_env.analysis import figures

p = argparse.ArgumentParser(description="the hsv_env tour", allow_abbrev=False)
p.add_argument("--episodes", type=int, default=25, help="episodes per group (default: 25)")
p.add_argument("--out", default="runs/tour", help="folder of the figure (default: runs/tour)")
a, _ = p.parse_known_args()  # (a notebook kernel's own arguments are left alone)

# %% [markdown]
# ## One episode: the env, its observation and a controller of one's own

# %%
env = gym.make("HSVCentroid-v0", severity="severe")
obs, info = env.reset(seed=0)
policy = RateDamper()
policy.reset()
for _ in range(1000):
    obs, reward, terminated, truncated, info = env.step(policy(obs))
    if terminated or truncated:
        break
print("flew", info["t"], "s; rate error (rad/s):", hsv_env.decode_observation(obs)["rate_error"])

# %% [markdown]
# ## Paired against TSMC on the benchmark's episodes, in one call
#
# Success, IQM, mean, the paired difference with its 95 % interval, P(better), the verdict and
# the excess over the oracle floor, per severity on `public`, per fault kind, faulty surface and
# delay on `faults`.

# %%
public = ev.compare(RateDamper(), "public", label="RateDamper", episodes=a.episodes)
print(public)
row = public.row("RateDamper", "severe")
print(f"severe: {row['verdict']} than TSMC by {row['diff']:+.4f} deg/s, "
      f"P(better) = {row['p_better']:.2f}")  # fmt: skip

# %%
faults = ev.compare(RateDamper(), "faults", label="RateDamper", episodes=a.episodes)
for r in faults.table("fault"):
    print(f"{r['fault']:>13} {r['label']:<34} success {100 * r['success_rate']:5.1f} %")

# %% [markdown]
# ## A faulted episode with its true surface positions
#
# The first stuck-surface episode of the `faults` suite, flown by TSMC and the law above; the
# figure marks the fault onset and plots δR, δL, δr (what `python -m hsv_env.scenario --plot`
# draws from the command line).

# %%
from pathlib import Path  # noqa: E402

from hsv_env import controllers  # noqa: E402

episode = next(e for e in ev.load_suite("faults")["episodes"] if e["fault"] == "stuck")
flown = {
    "tsmc": ev.run_episode(controllers.make("tsmc"), episode, record=True),
    "RateDamper": ev.run_episode(RateDamper(), episode, record=True),
}
out = Path(a.out)
out.mkdir(parents=True, exist_ok=True)
title = f"episode {episode['id']}: {figures.describe_fault(episode['options'])}"
figures.tracking_figure(flown, out / "fault.png", title, figures.onset_of(episode["options"]),
                        figures.fault_of(episode["options"]))  # fmt: skip
surface = [s for s, _ in figures.SURFACE_LABELS].index(episode["options"]["fault"]["surface"])
stuck = np.ptp(np.degrees(flown["tsmc"].trajectory["deflection"][-100:, surface]))
print(f"wrote {out / 'fault.png'} ({title}); the stuck surface moved {stuck:.4f} deg at the end")
