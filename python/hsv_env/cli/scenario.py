"""Fly one custom scenario with several controllers: ``python -m hsv_env.scenario``.

``--options`` takes the reset options of HSVCentroid-v0 (the README's ``reset(options=...)`` keys),
as a JSON object or as the path of a JSON file; every key left out is drawn with ``--seed``. The
scenario is resolved once and every controller flies exactly that episode. Output:

- ``--plot PNG``: p, q, r against their references, the errors ω − ω_ref, the commands, the true
  surface positions δR, δL, δr and the shift r(t), with the shift onset and the fault onset
  marked and the fault and delay in the title ([`hsv_env.analysis.figures.tracking_figure`][hsv_env.analysis.figures.tracking_figure]);
- ``--csv CSV``: one row per controller and control step (t = 0 is the reset) with the columns
  ``controller,t,p,q,r,p_ref,q_ref,r_ref,da,de,dr,e_p,e_q,e_r,dx,dy,dz`` in SI units: t in s, rates
  and errors in rad/s, the commanded virtual deflections in rad, the shift in m;
- on stdout, a markdown table of each controller's success and RMS errors (deg/s).

Example::

    python -m hsv_env.scenario --options '{"severity": "severe", "shift": {"profile": "step",
        "vector": [0.8, 0.2, 0.0], "onset": 2.0}}' --plot out.png --csv out.csv

A bad option, file or output path prints one line naming the problem and exits with status 2,
before anything is written.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import evaluation as ev
from ..analysis.figures import LABELS, describe_fault, fault_of, onset_of, tracking_figure
from ..entries import LEARNED, NAMES, make
from ..envs import HSVCentroidEnv
from ..errors import HSVError
from ..options import RESET_OPTIONS_HELP
from ..policies import load
from ._common import (
    ArgumentParser,
    HelpFormatter,
    Outputs,
    UsageError,
    json_file,
    names,
    run,
    writable_file,
)

DEFAULT_CONTROLLERS = ("tsmc", "tsmc_rbf", "tsmc_smdo")
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def load_options(text: str) -> dict[str, Any]:
    """``--options``: a JSON object, or the path of a file holding one."""
    src = "--options"
    try:
        value = json.loads(text)
    except RecursionError:
        raise UsageError("--options: JSON nested too deeply") from None
    except json.JSONDecodeError:
        path = Path(text)
        if not path.is_file():
            raise UsageError(
                f"--options: neither a JSON object nor a readable file: {text!r}"
            ) from None
        src = f"--options {path}"
        value = json_file(path, "--options")
    if not isinstance(value, dict):
        raise UsageError(
            f"{src}: expected a JSON object of reset options, got {type(value).__name__}"
        )
    return value


def _check_output(flag: str, path: Path | None, suffixes: Sequence[str] | None = None) -> None:
    if path is None:
        return
    if path.is_dir():
        raise UsageError(f"{flag}: {path} is a folder, not a file")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise UsageError(f"{flag}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise UsageError(f"{flag}: folder {parent} is not writable")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise UsageError(f"{flag}: {path} must end in one of {', '.join(suffixes)}")
    writable_file(path, flag)  # never a FIFO or a device, a link written through


def resolve(options: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """The fully resolved scenario (``info["scenario"]``) of ``options`` drawn with ``seed``."""
    try:
        _, info = HSVCentroidEnv().reset(seed=seed, options=dict(options))
    except (HSVError, ValueError, TypeError) as e:
        raise UsageError(f"--options: {e}") from None
    return info["scenario"]


def fly(
    scenario: Mapping[str, Any], controllers: Sequence[str], policies: Sequence[str] = ()
) -> dict[str, Any]:
    """Each entry's recorded [`EpisodeResult`][hsv_env.evaluation.EpisodeResult] on ``scenario``: the
    controllers by name, then each policy path of ``policies`` (keyed and labelled by its path)."""
    episode = {
        "id": "scenario",
        "severity": scenario.get("severity", "custom"),
        "options": scenario,
    }
    out = {}
    for name in [*controllers, *policies]:
        option = "--controllers" if name in controllers else "--policy"
        try:
            pol = make(name) if name in controllers else load(name)
        except ModuleNotFoundError as e:
            raise UsageError(
                f"{option} {name}: needs {e.name}, install the train extra (pip install 'hsv_env[train]')"
            ) from None
        except (HSVError, ValueError, OSError) as e:
            raise UsageError(f"{option} {name}: {e}") from None
        out[name] = ev.run_episode(pol, episode, record=True)
    return out


def metrics_table(histories: Mapping[str, Any], onset: float | None) -> str:
    """A markdown table: success, RMS |e|, RMS per axis (deg/s), peak |e| after the onset."""
    lines = [
        "| controller | success | RMS (deg/s) | RMS p / q / r (deg/s) | peak after onset p / q / r (deg/s) |",
        "|---|---|---|---|---|",
    ]
    for name, res in histories.items():
        tr = res.trajectory
        e = np.degrees(np.abs(tr["rate"][1:] - tr["rate_ref"][1:]))
        after = tr["t"][1:] >= (onset if onset is not None else 0.0)
        peak = e[after].max(axis=0) if after.any() else np.full(3, np.nan)
        m = res.metrics
        ok = "yes" if res.success else f"no ({res.termination_reason})"
        lines.append(
            f"| {LABELS.get(name, name)} | {ok} | {m['rms']:.4f} | {m['rms_p']:.4f} / "
            f"{m['rms_q']:.4f} / {m['rms_r']:.4f} | {peak[0]:.4f} / {peak[1]:.4f} / {peak[2]:.4f} |"
        )
    return "\n".join(lines)


def default_title(scenario: Mapping[str, Any]) -> str:
    """The shift, the reference, the actuator fault and the transport delay of a scenario."""
    sh = scenario.get("shift") or {}
    ref = (scenario.get("reference") or {}).get("kind", "?")
    if sh.get("profile", "none") == "none":
        text = f"No shift, {ref} reference"
    else:
        vec = ", ".join(f"{v:.3g}" for v in sh["vector"])
        text = f"{sh['profile']} shift r̄ = [{vec}] m from t0 = {sh['onset']:.3g} s, {ref} reference"
    fault = describe_fault(scenario)
    return f"{text}\n{fault}" if fault else text


def _parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        prog="python -m hsv_env.scenario",
        description="Fly one custom HSVCentroid-v0 scenario with several controllers and plot "
        "p, q, r against their references, with error panels, the commands, the true surface "
        "positions and the shift, the shift and fault onsets marked.",
        epilog="example, a stuck left elevon and a 30 ms delay: python -m hsv_env.scenario "
        "--options '{\"fault\": {\"kind\": \"stuck\", \"surface\": \"left_elevon\", \"onset\": 2.0, "
        "\"offset\": 5.0}, \"delay\": 3}' --plot fault.png",
        formatter_class=HelpFormatter, allow_abbrev=False,
    )  # fmt: skip
    p.add_argument("--options", required=True, metavar="JSON|FILE",
                   help="reset options as a JSON object or the path of a JSON file (keys left out "
                        f"are drawn with --seed; required): {RESET_OPTIONS_HELP}")  # fmt: skip
    p.add_argument("--controllers", nargs="+", default=list(DEFAULT_CONTROLLERS), metavar="NAME",
                   help=f"controllers to fly, any of {', '.join(NAMES)}, space- or comma-separated "
                        f"({', '.join(LEARNED)} need the train extra)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0,
                   help="seed that draws every option left out of --options")  # fmt: skip
    p.add_argument("--plot", type=Path, metavar="PNG",
                   help="write the figure here, .png, .pdf or .svg (default: no figure)")  # fmt: skip
    p.add_argument("--csv", type=Path, metavar="CSV",
                   help="write the time histories here, SI units (default: no CSV)")  # fmt: skip
    p.add_argument("--policy", action="append", default=[], metavar="PATH",
                   help="a policy of one's own, flown as an entry labelled with PATH: a training run "
                        "dir or a model .zip with its sidecar (repeatable)")  # fmt: skip
    p.add_argument(
        "--title", help="figure title (default: the shift, the reference, the fault and the delay)"
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.scenario", _main, argv)


def _main(argv: Sequence[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    controllers = names(a.controllers, "--controllers", NAMES)
    options = load_options(a.options)
    _check_output("--plot", a.plot, PLOT_SUFFIXES)
    _check_output("--csv", a.csv)
    if a.plot is not None and a.csv is not None and a.plot.resolve() == a.csv.resolve():
        raise UsageError("--plot and --csv name the same file")
    scenario = resolve(options, a.seed)
    histories = fly(scenario, controllers, a.policy)
    onset = onset_of(scenario)
    written: list[Path] = []
    try:
        with Outputs() as out:  # both files, or neither
            if a.plot is not None:
                title = a.title or default_title(scenario)
                tracking_figure(histories, out.path(a.plot, "--plot"), title, onset,
                                fault_of(scenario))  # fmt: skip
                written.append(a.plot)
            if a.csv is not None:
                ev.write_tracking_csv(histories, out.path(a.csv, "--csv"))
                written.append(a.csv)
    except (OSError, UsageError) as e:
        raise UsageError(f"cannot write the output: {e}") from None
    print(metrics_table(histories, onset))
    print(f"scenario: {json.dumps(scenario)}", file=sys.stderr)
    for dest in written:
        print(f"wrote {dest}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
