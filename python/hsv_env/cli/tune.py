"""Training sweeps on Ray Tune: ``python -m hsv_env.train.tune`` (``hsv-env tune``).

The sweep itself is [`hsv_env.train.sweep.sweep`][hsv_env.train.sweep.sweep] (the library; Ray runs its trials).
"""

from __future__ import annotations

from pathlib import Path

from ..train.sweep import DEFAULT_CONFIG, sweep
from ._common import ArgumentParser, HelpFormatter, run


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.train.tune", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m hsv_env.train.tune", description=__doc__.splitlines()[0],
                                formatter_class=HelpFormatter)  # fmt: skip
    p.add_argument(
        "--config", default=str(DEFAULT_CONFIG), metavar="YAML", help="training config YAML"
    )
    p.add_argument("--seeds", type=int, default=3, metavar="N", help="seeds per configuration")
    p.add_argument(
        "--grid",
        metavar="JSON",
        help='JSON {"section.key": [values, ...]}: the swept values (default: no grid, one configuration)',
    )
    p.add_argument(
        "--set",
        dest="fixed",
        metavar="JSON",
        help='JSON {"section.key": value}: fixed overrides (default: none)',
    )
    p.add_argument(
        "--timesteps",
        type=int,
        metavar="N",
        help="training steps per trial (default: the config's)",
    )
    p.add_argument(
        "--eval-freq",
        type=int,
        metavar="N",
        help="validation every this many steps (default: the config's)",
    )
    p.add_argument(
        "--out", type=Path, metavar="DIR", help="sweep folder (default: runs/tune/<config name>)"
    )
    p.add_argument(
        "--address", help="join a Ray cluster: 'auto' or 'ray://host:port' (default: a local Ray)"
    )
    p.add_argument("--cpus", type=int, metavar="N", help="CPUs of the local Ray (default: all)")
    a = p.parse_args(argv)
    out = a.out or Path("runs") / "tune" / Path(a.config).stem
    try:
        r = sweep(a.config, a.grid, a.seeds, out, a.address, a.cpus, a.timesteps, a.eval_freq, a.fixed,
                  name=Path(a.config).stem)  # fmt: skip
    except ValueError as e:
        p.error(str(e))
    print((Path(r["out"]) / "summary.md").read_text())
    return 0
