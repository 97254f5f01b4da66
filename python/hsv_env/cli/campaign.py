"""Monte-Carlo campaigns on Ray: ``python -m hsv_env.campaign`` (docs/benchmark.md §4–§5).

    python -m hsv_env.campaign --controllers tsmc,tsmc_smdo,ppo --episodes 10000 --out campaign_out

The campaign itself (chunks, Ray, resume, summaries, worst cases, throughput) is
:mod:`hsv_env.monte_carlo`'s; ``hsv_env.monte_carlo.run_campaign(...)`` is the library call.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import InvalidInputError
from ..monte_carlo import (
    CONDITIONS,
    CONTROLLERS,
    DEFAULT_BATCH,
    DEFAULT_CHUNK,
    WORST_CASES,
    parse_controllers,
    parse_severities,
    run_campaign,
    throughput,
    to_markdown,
    worst_markdown,
)
from ._common import UsageError, run


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see :mod:`hsv_env.cli._common`)."""
    return run("python -m hsv_env.campaign", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hsv_env.campaign", description=__doc__.splitlines()[0])
    p.add_argument("--controllers", default="tsmc,tsmc_smdo,ppo",
                   help=f"comma-separated, of {', '.join(CONTROLLERS)}")  # fmt: skip
    p.add_argument("--episodes", type=int, default=1000, help="episodes per controller")
    p.add_argument("--severity", nargs="+", default=["all"],
                   help="severities (comma- or space-separated) or 'all'")  # fmt: skip
    p.add_argument("--conditions", default="realistic", choices=CONDITIONS)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("campaign_out"))
    p.add_argument("--address", help="join a Ray cluster: 'auto' or 'ray://host:port'")
    p.add_argument("--chunk", type=int, default=DEFAULT_CHUNK,
                   help=f"episodes per chunk (one Ray task), a multiple of --batch (default {DEFAULT_CHUNK})")
    p.add_argument("--batch", type=int, default=DEFAULT_BATCH,
                   help=f"episodes flown in lockstep by the batched evaluator (default {DEFAULT_BATCH})")
    p.add_argument("--backend", default="ray", choices=("ray", "local"))
    p.add_argument("--workers", type=int, help="CPUs of the local Ray (default: all)")
    p.add_argument("--policy", help="PPO policy: run directory or model .zip (default: the shipped one)")
    p.add_argument("--worst", type=int, default=WORST_CASES, help="worst cases kept per controller")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--throughput", action="store_true",
                   help="measure episodes/s: in-process sweep vs 1 and 2 Ray workers per chunk size")  # fmt: skip
    p.add_argument("--repeats", type=int, default=3, help="with --throughput: runs per figure")
    a = p.parse_args(argv)
    try:
        if a.throughput:
            ctrl = parse_controllers(a.controllers)[0]
            sev = parse_severities(a.severity)[0]
            throughput(a.episodes, repeats=a.repeats, controller=ctrl, severity=sev,
                       conditions=a.conditions, out=a.out)  # fmt: skip
            return 0
        r = run_campaign(a.controllers, a.episodes, a.severity, a.conditions, a.seed, a.out,
                         a.address, a.chunk, a.backend, a.batch, a.workers, a.policy,
                         not a.no_progress, a.worst)  # fmt: skip
    except InvalidInputError as e:  # one line, not the usage block
        raise UsageError(str(e)) from None
    print(to_markdown(r["summary"]))
    print(worst_markdown(r["worst_cases"]))
    t = r["timing"]
    print(f"{t['episodes_run']} episodes in {t['seconds']:.1f} s ({t['episodes_per_s']:.1f} episodes/s) "
          f"on {t['workers']} worker process(es); results in {a.out}", file=sys.stderr)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
