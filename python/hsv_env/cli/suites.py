"""Rebuilds the scenario suites (:func:`hsv_env.suites.build`): ``python -m hsv_env.suites.generate
[--suite public|ideal|all] [--per-severity 25] [--out DIR] [--force]``.

The suites are written to ``--out`` (default ``./suites``, a directory outside the package, one
``<name>.json`` per suite). Writing into the packaged directory (``hsv_env/suites``) overwrites
the shipped suites and is refused unless ``--force`` is given.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..suites import MAX_PER_SEVERITY, PACKAGE_DIR, SUITES, build
from ._common import HelpFormatter, Outputs, UsageError, bounded, run, writable_file

DEFAULT_OUT = Path("suites")


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see :mod:`hsv_env.cli._common`)."""
    return run("python -m hsv_env.suites.generate", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m hsv_env.suites.generate",
        description="Rebuild the packaged scenario suites (public: realistic, ideal: ideal).",
        formatter_class=HelpFormatter,
    )
    p.add_argument("--suite", choices=[*SUITES, "all"], default="all",
                   help="which suite to build (default: all)")  # fmt: skip
    p.add_argument("--per-severity", type=int, default=25,
                   help="episodes per severity (default: 25, the minimum of docs/benchmark.md §3)")  # fmt: skip
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help="output directory, one <suite>.json each (default: ./suites, outside the package)")  # fmt: skip
    p.add_argument("--force", action="store_true",
                   help="allow overwriting the packaged suites in hsv_env/suites")  # fmt: skip
    a = p.parse_args(argv)
    bounded(a.per_severity, "--per-severity", 1, MAX_PER_SEVERITY)
    out = a.out
    names = list(SUITES) if a.suite == "all" else [a.suite]
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: not a directory")
    targets = [writable_file(out / f"{n}.json", "--out") for n in names]
    packaged = [t for t in targets if t.resolve().parent == PACKAGE_DIR and t.exists()]
    if packaged and not a.force:
        print(
            f"refusing to overwrite the packaged suite {packaged[0]} (give --force to do it)",
            file=sys.stderr,
        )
        return 2
    suites = {n: build(a.per_severity, n) for n in names}
    with Outputs() as files:  # every suite, or none
        for n, t in zip(names, targets, strict=True):
            files.path(t, "--out").write_text(json.dumps(suites[n], indent=1) + "\n")
    for n, t in zip(names, targets, strict=True):
        print(f"wrote {len(suites[n]['episodes'])} episodes ({SUITES[n]}) to {t}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
