"""Rebuilds the scenario suites ([`hsv_env.suites.build`][hsv_env.suites.build]): ``python -m hsv_env.suites.generate [--suite public|ideal|tune|all]
[--per-severity N] [--out DIR] [--force]``.

The suites are those of the registry `hsv_env.suites.SUITES` (docs/benchmark.md §3.3):
``public`` (250 episodes per severity, ``realistic``: the benchmark), ``ideal`` (100 per
severity, ``ideal``: the paper's setting; its seeds are those of the version-1 public suite,
value for value) and ``tune`` (the tuning split, 100 per severity, seeds 800000+, not shipped).
Episode k of severity j uses the seed ``base + 1000·j + k``; the env draws its scenario from that
seed and the fully resolved options (``info["scenario"]``: every drawn quantity) are stored.
Replaying an entry is ``env.reset(options=entry["options"])``; the seed is kept for provenance.

The suites are written to ``--out`` (default ``./suites``, a directory outside the package, one
``<name>.json`` per suite). Writing into the packaged directory (``hsv_env/suites``) overwrites
the shipped suites and is refused unless ``--force`` is given; ``tune`` is never written there.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..suites import MAX_PER_GROUP, PACKAGE_DIR, SUITES, build
from ._common import ArgumentParser, HelpFormatter, Outputs, UsageError, bounded, run, writable_file

DEFAULT_OUT = Path("suites")


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.suites.generate", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(
        prog="python -m hsv_env.suites.generate",
        description="Rebuild the scenario suites (public: realistic, ideal: ideal, tune: the tuning split).",
        formatter_class=HelpFormatter,
    )
    p.add_argument("--suite", choices=[*SUITES, "all"], default="all",
                   help="which suite to build (default: all shipped ones)")  # fmt: skip
    p.add_argument("--per-severity", type=int, default=None,
                   help="episodes per severity (default: the suite's, 250 public, 100 ideal and tune)")  # fmt: skip
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR",
                   help="output folder, one <suite>.json each (default: ./suites, outside the package)")  # fmt: skip
    p.add_argument("--force", action="store_true",
                   help="allow overwriting the packaged suites in hsv_env/suites")  # fmt: skip
    a = p.parse_args(argv)
    if a.per_severity is not None:
        bounded(a.per_severity, "--per-severity", 1, MAX_PER_GROUP)
    out = a.out
    names = [n for n, s in SUITES.items() if s.shipped] if a.suite == "all" else [a.suite]
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: not a directory")
    # a suite file in --out that links out of it is refused (it could name a packaged file)
    targets = [writable_file(out / f"{n}.json", "--out", folder=out) for n in names]
    in_package = [
        t for t, n in zip(targets, names, strict=True) if t.resolve().parent == PACKAGE_DIR
    ]
    if any(not SUITES[t.stem].shipped for t in in_package):
        raise UsageError("--out: the tuning split is never written into the package")
    packaged = [t for t in in_package if t.exists()]
    if packaged and not a.force:
        print(
            f"refusing to overwrite the packaged suite {packaged[0]} (give --force to do it)",
            file=sys.stderr,
        )
        return 2
    suites = {n: build(n, a.per_severity) for n in names}
    with Outputs() as files:  # every suite, or none
        for n, t in zip(names, targets, strict=True):
            files.path(t, "--out").write_text(json.dumps(suites[n], indent=1) + "\n")
    for n, t in zip(names, targets, strict=True):
        print(f"wrote {len(suites[n]['episodes'])} episodes ({SUITES[n].conditions}) to {t}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
