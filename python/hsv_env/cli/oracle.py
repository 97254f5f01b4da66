"""The oracle floor on a shipped suite: ``python -m hsv_env.oracle`` (docs/benchmark.md §4).

    python -m hsv_env.oracle --suite faults

flies the planner with privileged information on every episode of the suite, as chunks of
episodes on Ray workers (a local Ray on the loopback interface, or a cluster with
``--address``), and writes ``oracle_<suite>.json`` into the package's suite folder (or
``--out``): the results that ``python -m hsv_env.bench`` reads for the oracle's row instead of
flying it (``hsv_env.oracle_results``).

    python -m hsv_env.oracle --tune stuck --episodes 100 --settings '{}' '{"iterations": 5}'

compares planner settings on tuning episodes of HSVCentroidFaults-v0 with one fault kind (seeds
from ``hsv_env.oracle_results.TUNING_SEED_BASE``, never a shipped suite): per variant its
successes, the mean ``rms_after_onset`` over the episodes every variant flies, its CPU time and
the episodes it fails. It writes nothing.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .. import evaluation as ev
from .. import oracle_results
from ..controllers import Oracle
from ..errors import InvalidInputError
from ._common import ArgumentParser, HelpFormatter, UsageError, bounded, json_value, run


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.oracle", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m hsv_env.oracle", description=__doc__.splitlines()[0],
                                formatter_class=HelpFormatter)  # fmt: skip
    p.add_argument("--suite", default="public", metavar="NAME",
                   help="a shipped suite (public, ideal, faults) or a suite JSON file")  # fmt: skip
    p.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="the results file (default: oracle_<suite>.json in the package's suite folder)")  # fmt: skip
    p.add_argument("--address", default=None,
                   help="join a Ray cluster: 'auto' or 'ray://host:port' (default: a local Ray)")  # fmt: skip
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="CPUs of the local Ray (default: all)")  # fmt: skip
    p.add_argument("--chunk", type=int, default=oracle_results.DEFAULT_CHUNK, metavar="N",
                   help="episodes per Ray task")  # fmt: skip
    p.add_argument("--local", action="store_true", help="fly in this process, without Ray")
    p.add_argument("--tune", metavar="KIND", default=None,
                   help="compare --settings on tuning episodes with this fault kind instead of flying a suite (default: off)")  # fmt: skip
    p.add_argument("--episodes", type=int, default=100, metavar="N",
                   help="tuning episodes of --tune")  # fmt: skip
    p.add_argument("--settings", nargs="+", default=["{}"], metavar="JSON",
                   help="planner settings to compare with --tune, one JSON object each")  # fmt: skip
    a = p.parse_args(argv)
    if a.tune is not None:
        return _tune(a.tune, bounded(a.episodes, "--episodes", 1, 1000), a.settings)
    if a.workers is not None:
        bounded(a.workers, "--workers", 1, 4096)
    suite = ev.load_suite(a.suite)
    out = a.out if a.out is not None else oracle_results.path_of(str(suite["name"]))
    n = len(suite["episodes"])
    done = [0]

    def progress(k: int) -> None:
        done[0] += k
        print(f"\roracle: {done[0]}/{n} episodes", end="", file=sys.stderr, flush=True)

    cmd = "python -m hsv_env.oracle " + " ".join(argv if argv is not None else sys.argv[1:])
    doc = oracle_results.make(suite, out, cmd.strip(), address=a.address, num_cpus=a.workers,
                              chunk=a.chunk, local=a.local, progress=progress)  # fmt: skip
    ok = sum(bool(r["success"]) for r in doc["episodes"])
    print(f"\n{out}: {len(doc['episodes'])} episodes, {ok} flown, {doc['seconds']} s",
          file=sys.stderr)  # fmt: skip
    return 0


def _tune(kind: str, n: int, settings: list[str]) -> int:
    """``--tune``: the variants' table on the tuning episodes, printed."""
    variants = []
    for text in settings:
        v = json_value(text, "--settings")
        if not isinstance(v, dict):
            raise UsageError(f"--settings: expected a JSON object, got {text!r:.60}")
        variants.append(v)
    for v in variants:  # every variant checked before any flies
        Oracle(**v)
    try:
        suite = oracle_results.tuning_suite(kind, n)
    except InvalidInputError as e:
        raise UsageError(f"--tune: {e}") from None
    print(f"oracle settings on {len(suite['episodes'])} tuning episodes with fault kind {kind} "
          f"(seeds from {oracle_results.TUNING_SEED_BASE}), on {ev.cpu_model()}")  # fmt: skip
    print(
        "| settings | success | mean rms_after_onset on the episodes all fly (°/s) | wall s | failed |"
    )
    print("|---|---|---|---|---|")
    for r in oracle_results.compare_settings(suite, variants):
        print(f"| `{json.dumps(r['settings'])}` | {r['successes']}/{r['episodes']} | "
              f"{r['mean_rms']:.4f} | {r['seconds']} | {', '.join(r['failed']) or '-'} |")  # fmt: skip
    return 0
