"""The command-line tools, apart from the library: one module per command, each with a
``main(argv) -> int``, sharing [`hsv_env.cli._common`][hsv_env.cli._common] (one error contract, one help format).

A command imports the library only, never another command. Each one runs as
``python -m hsv_env.<command>`` (a two-line module beside the library, [`ENTRY_MODULES`][hsv_env.cli.ENTRY_MODULES]) or as
``hsv-env <command>`` / ``python -m hsv_env <command>``; ``hsv-env`` alone lists them.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
from collections.abc import Sequence

from . import _common

#: Command name -> what it does, in one line.
COMMANDS: dict[str, str] = {
    "bench": "the benchmark: shipped policies and baselines on a suite, tables and figures (make bench)",
    "evaluate": "score training runs or saved models on a suite (several runs = seeds, pooled)",
    "scenario": "fly one custom scenario with several controllers: figure, CSV and metrics",
    "compare": "the paper's Figure 8/9 comparison on its fixed scenario",
    "campaign": "Monte-Carlo campaigns on Ray or locally: summaries, worst cases, throughput",
    "zero_input": "the open-loop response to a centroid shift (the paper's Figures 4-6)",
    "perf": "speed and memory of the single and vector envs",
    "suites": "rebuild the packaged scenario suites",
    "train": "train a PPO/SAC policy from a configuration of train/configs (train extra)",
    "tune": "sweep a grid of training configurations on Ray Tune (train and ray extras)",
    "report": "tables of trained runs against the sliding-mode baselines, learning curves",
    "gains": "retune the sliding-mode gain presets on the tuning split",
    "oracle": "fly the oracle floor (the privileged planner) on a suite into its results file (Ray)",
    "corridor": "the flight-condition corridor of the suites: altitude and Mach of their episodes",
    "faults_grid": "feasibility grid of the actuator faults: oracle and baselines per fault, surface and flight condition",
}
#: Command name -> the module ``python -m`` runs it as.
ENTRY_MODULES: dict[str, str] = {
    **{name: f"hsv_env.{name}" for name in COMMANDS},
    "suites": "hsv_env.suites.generate",
    "train": "hsv_env.train.__main__",
    "tune": "hsv_env.train.tune",
    "report": "hsv_env.train.report",
    "gains": "hsv_env.train.gains",
}
PROG = "hsv-env"


def _interrupted_while_importing(signum: int, frame: object) -> None:
    print(f"python -m {_RUNNING}: interrupted", file=sys.stderr, flush=True)
    os._exit(130)


def _quiet_ctrl_c_while_importing() -> None:
    """Under ``python -m <entry module>``, Ctrl-C while the command's imports load (torch, SB3:
    seconds) is one line and status 130, like Ctrl-C during the command
    ([`hsv_env.cli._common.run`][hsv_env.cli._common.run], which restores Python's handler). A library import of
    [`hsv_env.cli`][hsv_env.cli] changes nothing."""
    global _RUNNING
    spec = getattr(sys.modules.get("__main__"), "__spec__", None)
    name = getattr(spec, "name", None)
    if name in {*ENTRY_MODULES.values(), "hsv_env.__main__"} and (
        signal.getsignal(signal.SIGINT) is signal.default_int_handler
    ):
        _RUNNING = str(name).removesuffix(".__main__")
        signal.signal(signal.SIGINT, _interrupted_while_importing)


_RUNNING = ""
_quiet_ctrl_c_while_importing()


def usage() -> str:
    """The list of commands, one line each."""
    width = max(map(len, COMMANDS))
    lines = [
        f"usage: {PROG} COMMAND [ARGS ...]   (or python -m hsv_env COMMAND ...)",
        "",
        "commands:",
    ]
    lines += [f"  {name:<{width}}  {text}" for name, text in COMMANDS.items()]
    lines += ["", f"{PROG} COMMAND --help documents each. python -m MODULE runs the same command:"]
    lines += [
        f"  {name:<{width}}  python -m {module.removesuffix('.__main__')}"
        for name, module in ENTRY_MODULES.items()
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``hsv-env COMMAND ARGS``: runs the command's ``main(ARGS)``; no command lists them."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(usage())
        return 0
    name = args[0].replace("-", "_")
    if name not in COMMANDS:
        print(
            f"{PROG}: error: unknown command {args[0]!r} (one of {', '.join(COMMANDS)})",
            file=sys.stderr,
        )
        return 2
    _common.INVOKED_AS = f"{PROG} {args[0]}"  # its usage and error lines name what was typed
    try:
        return int(importlib.import_module(f"{__name__}.{name}").main(args[1:]))
    finally:
        _common.INVOKED_AS = None
