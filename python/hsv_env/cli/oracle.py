"""The oracle floor on a shipped suite: ``python -m hsv_env.oracle`` (docs/benchmark.md §4).

    python -m hsv_env.oracle --suite faults

flies the planner with privileged information on every episode of the suite, as chunks of
episodes on Ray workers (a local Ray on the loopback interface, or a cluster with
``--address``), and writes ``oracle_<suite>.json`` into the package's suite folder (or
``--out``): the results that ``python -m hsv_env.bench`` reads for the oracle's row instead of
flying it ([`hsv_env.oracle_results`][hsv_env.oracle_results]).
"""

from __future__ import annotations

import sys
from pathlib import Path

from .. import evaluation as ev
from .. import oracle_results
from ._common import ArgumentParser, HelpFormatter, bounded, run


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
    a = p.parse_args(argv)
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
