"""Monte-Carlo campaigns on Ray: ``python -m hsv_env.campaign`` (docs/benchmark.md §4–§5).

    python -m hsv_env.campaign --controllers tsmc,tsmc_smdo,ppo --episodes 10000 --out runs/campaign

The campaign itself (chunks, Ray, resume, summaries, worst cases, throughput) is
[`hsv_env.monte_carlo`][hsv_env.monte_carlo]'s; ``hsv_env.monte_carlo.run_campaign(...)`` is the library call.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..entries import NAMES
from ..errors import InvalidInputError
from ..monte_carlo import (
    CONDITIONS,
    DEFAULT_BATCH,
    DEFAULT_CHUNK,
    ENV_IDS,
    WORST_CASES,
    entry_labels,
    parse_controllers,
    parse_severities,
    run_campaign,
    throughput,
    to_markdown,
    worst_markdown,
)
from ._common import ArgumentParser, HelpFormatter, UsageError, bounded, default_out, names, run


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.campaign", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m hsv_env.campaign", description=__doc__.splitlines()[0],
                                formatter_class=HelpFormatter)  # fmt: skip
    p.add_argument("--controllers", nargs="+", default=["tsmc", "tsmc_smdo", "ppo"], metavar="NAME",
                   help=f"controllers to fly, any of {', '.join(NAMES)} (space- or comma-separated)")  # fmt: skip
    p.add_argument("--episodes", type=int, default=1000, metavar="N",
                   help="episodes per controller (the same episodes for every controller)")  # fmt: skip
    p.add_argument("--severity", nargs="+", default=["all"], metavar="NAME",
                   help="severities of the episodes in turn, space- or comma-separated, or all")  # fmt: skip
    p.add_argument("--conditions", default="realistic", choices=CONDITIONS,
                   help="condition set of the episodes (docs/benchmark.md §2)")  # fmt: skip
    p.add_argument("--env", default=ENV_IDS[0], choices=ENV_IDS,
                   help="env the episodes are drawn from: HSVCentroidFaults-v0 adds its actuator "
                        "faults and delays (--severity all: its severities, no nominal)")  # fmt: skip
    p.add_argument("--suite", metavar="NAME",
                   help="fly the first --episodes episodes of this packaged suite (public, ideal, "
                        "faults) instead of drawing them; its conditions, --severity and --seed unused "
                        "(default: draw)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="campaign seed: episode i is the env's reset(seed=S + i)")  # fmt: skip
    p.add_argument("--out", type=Path, default=default_out("campaign"), metavar="DIR",
                   help="output folder (chunks, summaries, worst cases; a rerun resumes it)")  # fmt: skip
    p.add_argument(
        "--address", help="join a Ray cluster: 'auto' or 'ray://host:port' (default: a local Ray)"
    )
    p.add_argument("--chunk", type=int, default=DEFAULT_CHUNK, metavar="N",
                   help="episodes per chunk (one Ray task), a multiple of --batch")  # fmt: skip
    p.add_argument("--batch", type=int, default=DEFAULT_BATCH, metavar="N",
                   help="episodes flown in lockstep by the batched evaluator")  # fmt: skip
    p.add_argument("--backend", default="ray", choices=("ray", "local"),
                   help="run the chunks as Ray tasks, or in this process without Ray")  # fmt: skip
    p.add_argument("--workers", type=int, metavar="N", help="CPUs of the local Ray (default: all)")
    p.add_argument("--policy", metavar="PATH",
                   help="a policy of one's own, flown beside the controllers (the shipped ppo among them) as the "
                        "entry 'policy': a run dir or model .zip (loaded without unpickling), labelled with PATH "
                        "in summary.* and worst_cases.md, recorded in campaign.json (default: none)")  # fmt: skip
    p.add_argument("--worst", type=int, default=WORST_CASES, metavar="N",
                   help="worst cases kept per controller")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--throughput", action="store_true",
                   help="measure episodes/s: in-process sweep vs 1 and 2 Ray workers per chunk size")  # fmt: skip
    p.add_argument(
        "--repeats", type=int, default=3, metavar="N", help="with --throughput: runs per figure"
    )
    a = p.parse_args(argv)
    a.controllers = names(a.controllers, "--controllers", NAMES)
    a.severity = names(a.severity, "--severity")
    bounded(a.repeats, "--repeats", 1, 100)
    if a.workers is not None:
        bounded(a.workers, "--workers", 1, 4096)
    try:
        if a.throughput:
            ctrl = parse_controllers(a.controllers)[0]
            sev = parse_severities(a.severity)[0]
            throughput(a.episodes, repeats=a.repeats, controller=ctrl, severity=sev,
                       conditions=a.conditions, out=a.out)  # fmt: skip
            return 0
        r = run_campaign(a.controllers, a.episodes, a.severity, a.conditions, a.seed, a.out,
                         a.address, a.chunk, a.backend, a.batch, a.workers, a.policy,
                         not a.no_progress, a.worst, env_id=a.env, suite=a.suite)  # fmt: skip
    except InvalidInputError as e:  # one line, not the usage block
        raise UsageError(str(e)) from None
    print(to_markdown(r["summary"]))
    print(worst_markdown(r["worst_cases"], labels=entry_labels(r["spec"])))
    t = r["timing"]
    print(f"{t['episodes_run']} episodes in {t['seconds']:.1f} s ({t['episodes_per_s']:.1f} episodes/s) "
          f"on {t['workers']} worker process(es); results in {a.out}", file=sys.stderr)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
