"""The flight-condition corridor of the suites: ``python -m hsv_env.corridor --plot PNG``.

Draws the initial altitude and Mach number of every episode of each ``--suite`` (packaged names
or JSON paths) over the box of the ``realistic`` condition set, with the paper's point
([`hsv_env.analysis.figures.corridor_figure`][hsv_env.analysis.figures.corridor_figure]; the env page's figure:
``python -m hsv_env.corridor --suite public faults --plot docs/corridor.png``).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from .. import evaluation as ev
from ..analysis.figures import corridor_figure
from ._common import ArgumentParser, Outputs, run


def main(argv: Sequence[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.corridor", _main, argv)


def _main(argv: Sequence[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m hsv_env.corridor", description=__doc__.splitlines()[0])
    p.add_argument("--suite", nargs="+", default=["public"], metavar="NAME|JSON",
                   help="suites whose episodes to draw")  # fmt: skip
    p.add_argument("--plot", type=Path, required=True, metavar="PNG",
                   help="the figure (.png, .pdf or .svg; required)")  # fmt: skip
    a = p.parse_args(argv)
    suites = {str(s): ev.load_suite(s) for s in a.suite}
    cmd = "python -m hsv_env.corridor " + " ".join(argv if argv is not None else sys.argv[1:])
    with Outputs() as out:
        corridor_figure(
            suites, out.path(a.plot, "--plot"), note=f"{cmd.strip()} on {ev.cpu_model()}"
        )
    print(f"wrote {a.plot}", file=sys.stderr)
    return 0
