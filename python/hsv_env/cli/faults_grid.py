"""The feasibility grid of the actuator faults (docs/faults.md): ``python -m hsv_env.faults_grid``.

Flies the oracle and the baselines on every cell of fault kind × surface × parameter bound ×
flight condition (the corridor's corners and centre) of ``hsv_env.analysis.fault_feasibility``, ``--per-cell``
episodes each (cycling through the delays 0…4 steps), drawn from HSVCentroidFaults-v0 with
tuning seeds (never a shipped suite), and writes to ``--out``:

- ``grid.md``: the summary (per kind, surface and value), the flyability table (per kind ×
  surface × delay, oracle ≥ 98 % marked), the paired success differences against TSMC+SMDO and
  against the oracle, and the cell-by-cell tables, with the command and the CPU model; also
  printed;
- ``grid.json``: one row per cell and entry with the termination reasons of the failures;
- ``episodes.json``: one record per episode (its cell, delay, and each entry's outcome).

``--from DIR`` makes the tables again from a folder's ``episodes.json`` without flying;
``--update-docs FILE`` pastes them between the ``faults-grid`` and ``faults-grid-cells`` markers.
"""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path
from typing import Any

from .. import entries
from ..analysis import fault_feasibility as fg
from ..errors import InvalidInputError
from ..evaluation import cpu_model
from ..files import parse_json, read_text
from ._common import (
    ArgumentParser,
    HelpFormatter,
    Outputs,
    UsageError,
    json_value,
    marked_files,
    paste,
    run,
)

DEFAULT_ENTRIES = ("oracle", "mpc", "tsmc", "tsmc_smdo", "tsmc_rbf", "indi")
#: The reference of the paired success table: the best sliding-mode baseline.
REFERENCE = "tsmc_smdo"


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
    p.add_argument("--from", dest="from_dir", type=Path, metavar="DIR",
                   help="make the tables from DIR/episodes.json of an earlier run, without flying (default: fly the grid)")  # fmt: skip
    p.add_argument("--update-docs", type=Path, metavar="FILE",
                   help="paste the tables between <!-- faults-grid:start --> / <!-- faults-grid:end --> and <!-- faults-grid-cells:start --> / <!-- faults-grid-cells:end --> of FILE (default: none)")  # fmt: skip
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
    if a.from_dir is not None:
        records, names, head = _read_episodes(a.from_dir)
    else:
        eps = fg.episodes(grid, a.per_cell)
        results = fg.fly({n: entries.make(n) for n in a.controllers}, eps)
        records, names = fg.outcomes(grid, eps, results), list(a.controllers)
        args = sys.argv[1:] if argv is None else argv
        cmd = shlex.join(["python", "-m", "hsv_env.faults_grid", *args])
        head = (f"Made by `{cmd}` on {cpu_model()}; {a.per_cell} episodes per cell, "
                "successes/episodes.")  # fmt: skip
    rows = fg.tally(records)
    blocks = tables(records, rows, names, head)
    md = blocks["faults-grid"] + "\n" + blocks["faults-grid-cells"]
    texts = marked_files([a.update_docs], list(blocks)) if a.update_docs is not None else {}
    with Outputs() as out:
        out.path(a.out / "grid.md").write_text(md)
        out.path(a.out / "grid.json").write_text(json.dumps(rows, indent=1))
        doc = {"head": head, "entries": names, "episodes": records}
        out.path(a.out / "episodes.json").write_text(json.dumps(doc, indent=0))
        for path, text in texts.items():
            out.path(path).write_text(paste(text, blocks))
    print(md)
    print(f"wrote {a.out}/grid.md, grid.json", file=sys.stderr)
    return 0


def tables(
    records: list[dict[str, Any]], rows: list[dict[str, Any]], names: list[str], head: str
) -> dict[str, str]:
    """The generated blocks of docs/faults.md: ``faults-grid`` (summary, flyability, paired
    success) and ``faults-grid-cells`` (cell by cell)."""
    parts = [head, "", "**Per fault, surface and value** (over the flight conditions and delays)", "",
             fg.summary(records, names),
             "**Per fault kind × surface × delay** (over the values and flight conditions; the "
             "rule of docs/benchmark.md §3.2: the oracle flies at least 98 %)", "",
             fg.flyability(records, names)]  # fmt: skip
    for ref, what in ((REFERENCE, "TSMC+SMDO"), ("oracle", "the oracle")):
        if ref in names and len(names) > 1:
            parts += [f"**Paired success against {what}** (percentage points, entry − {what}, "
                      "same episodes, 95 % bootstrap interval)", "",
                      fg.paired_success(records, names, ref)]  # fmt: skip
    return {
        "faults-grid": "\n".join(parts),
        "faults-grid-cells": head + "\n" + fg.markdown(rows, names),
    }


def _read_episodes(folder: Path) -> tuple[list[dict[str, Any]], list[str], str]:
    """The records, entry names and head line of ``folder/episodes.json``."""
    try:
        doc = parse_json(read_text(folder / "episodes.json", "--from"), "--from")
    except InvalidInputError as e:
        raise UsageError(f"--from: {e}") from None
    if not (isinstance(doc, dict) and isinstance(doc.get("episodes"), list)
            and isinstance(doc.get("entries"), list) and isinstance(doc.get("head"), str)):  # fmt: skip
        raise UsageError(f"--from: {folder}/episodes.json is not a grid's episodes file")
    return doc["episodes"], [str(n) for n in doc["entries"]], doc["head"]


if __name__ == "__main__":
    raise SystemExit(main())
