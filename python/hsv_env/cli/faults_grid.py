"""The feasibility grid of the actuator faults (docs/faults.md): ``python -m hsv_env.faults_grid``.

Flies the oracle and the baselines on every cell of fault kind × surface × parameter bound ×
flight condition (the corridor's corners and centre) of [`hsv_env.faults`][hsv_env.faults], ``--per-cell``
episodes each, drawn from HSVCentroidFaults-v0 with tuning seeds (never a shipped suite), and
writes to ``--out``:

- ``grid.md``: one table per fault kind and parameter value, success count per surface and
  flight condition and entry, with the command and the CPU model; also printed;
- ``grid.json``: the same rows with the termination reasons of the failures.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .. import entries
from .. import faults as fg
from ..evaluation import cpu_model
from ._common import ArgumentParser, HelpFormatter, Outputs, UsageError, json_value, run

DEFAULT_ENTRIES = ("oracle", "tsmc", "tsmc_smdo", "indi")


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.faults_grid", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(
        prog="python -m hsv_env.faults_grid", description=__doc__.splitlines()[0],
        formatter_class=HelpFormatter,
    )  # fmt: skip
    p.add_argument("--controllers", nargs="+", default=list(DEFAULT_ENTRIES), metavar="NAME",
                   help=f"entries to fly, any of {', '.join(entries.NAMES)} (default: {', '.join(DEFAULT_ENTRIES)})")  # fmt: skip
    p.add_argument("--kinds", nargs="+", default=list(fg.PARAMETERS), metavar="KIND",
                   help=f"fault kinds, any of {', '.join(fg.PARAMETERS)} (default: all)")  # fmt: skip
    p.add_argument("--per-cell", type=int, default=6, metavar="N",
                   help="episodes per cell (default: 6)")  # fmt: skip
    p.add_argument("--values", metavar="JSON",
                   help='parameter values per kind instead of the bounds, e.g. \'{"stuck": [-1.5, 1.5]}\' (default: the bounds of each kind)')  # fmt: skip
    p.add_argument("--out", type=Path, default=Path("faults_grid_out"), metavar="DIR",
                   help="output folder for grid.md and grid.json (default: ./faults_grid_out)")  # fmt: skip
    a = p.parse_args(argv)
    if not 1 <= a.per_cell <= 100:
        raise UsageError(f"--per-cell: must be in [1, 100], got {a.per_cell}")
    for n in a.controllers:
        if n not in entries.NAMES:
            raise UsageError(f"--controllers: {n!r} is not one of {', '.join(entries.NAMES)}")
    values = None
    if a.values is not None:
        if len(a.values) > 100_000:
            raise UsageError("--values: longer than 100000 characters")
        values = json_value(a.values, "--values")
    try:
        grid = fg.cells(a.kinds, values=values)
    except ValueError as e:
        raise UsageError(f"--{e}" if str(e).startswith("values") else str(e)) from None
    policies = {n: entries.make(n) for n in a.controllers}
    rows, _ = fg.run_grid(policies, grid, a.per_cell)
    cmd = "python -m hsv_env.faults_grid " + " ".join(argv if argv is not None else sys.argv[1:])
    md = (f"Made by `{cmd.strip()}` on {cpu_model()}; {a.per_cell} episodes per cell "
          "(successes/episodes).\n" + fg.markdown(rows, a.controllers))  # fmt: skip
    with Outputs() as out:
        out.path(a.out / "grid.md").write_text(md)
        out.path(a.out / "grid.json").write_text(json.dumps(rows, indent=1))
    print(md)
    print(f"wrote {a.out}/grid.md, grid.json", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
