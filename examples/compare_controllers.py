"""Compare sliding-mode controllers on the same benchmark episodes, as the bench does.

python examples/compare_controllers.py [--per-severity 2] [--controllers tsmc tsmc_smdo]
"""

import argparse

from hsv_env import controllers
from hsv_env import evaluation as ev

p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.splitlines()[0])
p.add_argument("--per-severity", type=int, default=2, help="episodes per severity (default: 2)")
p.add_argument(
    "--controllers",
    nargs="+",
    default=["tsmc", "tsmc_smdo"],
    choices=controllers.NAMES,
    help="controllers to compare (default: tsmc tsmc_smdo)",
)
a = p.parse_args()

suite = ev.select(ev.load_suite("public"), per_severity=a.per_severity)
rows = []
for name in a.controllers:
    # the gain preset of the suite's conditions, as the bench chooses it
    results = ev.run_suite(controllers.make(name, preset="realistic"), suite)
    rows += ev.summarize(results, name)
print(ev.to_markdown(rows))
