"""The learned-vs-sliding-mode tables of docs/learned.md and the all-seeds learning-curve figure.

    python -m hsv_env.train.report --group "PPO residual=runs/a_s0,runs/a_s1,runs/a_s2" [--group ...]
        [--smc tsmc tsmc_smdo tsmc_rbf] [--suite public | --unseen 25] [--env-kwargs JSON]
        [--config train/configs/ppo_residual.yaml] [--out docs/learned] [--name results] [--curves FIG]

Every controller runs on the same episodes with the same env arguments (``--env-kwargs``, or the
``env`` section of ``--config`` without its distribution-only keys), so the rows compare. A group
is the seeds of one configuration, pooled with bootstrap intervals over seeds × episodes
(episodes resampled, the same for every seed, every seed kept; docs/benchmark.md §4;
[`hsv_env.evaluation.pooled_rows`][hsv_env.evaluation.pooled_rows]); a sliding-mode controller is one run. ``--unseen N``
draws N episodes per severity from that env's distribution (seeds 700000+, never used in training
or validation). Writes ``<out>/<name>.md`` and ``<out>/<name>.json``; ``--curves`` plots the validation curves of
every seed of every group in one figure.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from hsv_env import controllers
from hsv_env import evaluation as ev
from hsv_env.evaluation import (
    UNSEEN_SEED_BASE,
    draw_suite,
    evaluation_env_kwargs,
    pooled_markdown,
    pooled_rows,
)
from hsv_env.policies import PACKAGED, load, metadata

from ..files import read_json
from ..train.config import load_config
from ._common import ArgumentParser, HelpFormatter, default_out, run


def _groups(specs: list[str]) -> dict[str, list[str]]:
    out = {}
    for s in specs:
        if "=" not in s:
            raise SystemExit(f"--group: expected LABEL=RUN[,RUN...], got {s!r}")
        label, runs = s.split("=", 1)
        out[label] = [r for r in runs.split(",") if r]
    return out


def training_metadata(run: str) -> dict[str, Any]:
    """The training metadata of a group entry: a packaged policy name (``ppo``, ``ppo_residual``:
    the metadata shipped with it), a run directory or one of its model zips."""
    if run in PACKAGED:
        return metadata(run)
    run_dir = Path(run) if Path(run).is_dir() else Path(run).parent  # a run or one of its models
    path = run_dir / "metadata.json"
    if not path.exists():
        raise SystemExit(f"--curves: {run!r} is neither a packaged policy nor a run with {path}")
    return read_json(path, "--curves")


def curves(groups: dict[str, list[str]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    sizes: set[int] = set()
    for gi, (label, runs) in enumerate(groups.items()):
        for si, run_dir in enumerate(runs):
            meta = training_metadata(run_dir)
            c = meta["learning_curve"]
            sizes.add(int(meta.get("validation", {}).get("episodes", 16)))
            st = [e["timesteps"] for e in c]
            kw = {
                "color": f"C{gi}",
                "alpha": 0.8,
                "label": label if si == 0 else None,
                "marker": "o",
                "ms": 3,
            }
            a1.plot(st, [100 * e["success_rate"] for e in c], **kw)
            a2.plot(st, [e.get("score_rms", e["rms_mean"]) for e in c], **kw)
    a1.set_ylabel("validation success [%]")
    a2.set_ylabel("validation mean RMS error [deg/s]")
    a2.set_yscale("log")
    for a in (a1, a2):
        a.set_xlabel("environment steps")
        a.grid(alpha=0.3)
    a2.legend(fontsize=8)
    shown = " or ".join(str(n) for n in sorted(sizes))
    fig.suptitle(
        f"All seeds (one line per seed); validation: {shown} drawn episodes, seeds 900000+"
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.train.report", _main, argv)


def _parser() -> ArgumentParser:
    p = ArgumentParser(prog="python -m hsv_env.train.report", description=__doc__.splitlines()[0],
                                formatter_class=HelpFormatter)  # fmt: skip
    p.add_argument("--group", action="append", default=[],
                   help="LABEL=RUN[,RUN...]: seeds of one config; a RUN is a run directory, a model "
                        ".zip or a packaged policy name (repeatable)")  # fmt: skip
    p.add_argument(
        "--smc",
        nargs="*",
        default=["tsmc", "tsmc_smdo", "tsmc_rbf"],
        metavar="NAME",
        help="sliding-mode rows",
    )
    p.add_argument("--suite", default="public", metavar="NAME|JSON", help="suite name or JSON")
    p.add_argument(
        "--unseen",
        type=int,
        metavar="N",
        help="N drawn episodes per severity instead of --suite (default: off)",
    )
    p.add_argument(
        "--env-kwargs",
        type=json.loads,
        metavar="JSON",
        help="JSON env arguments for every controller (default: none)",
    )
    p.add_argument(
        "--config",
        metavar="YAML",
        help="take the env arguments from this training config's env section (default: none)",
    )
    p.add_argument(
        "--episodes", type=int, metavar="N", help="at most N episodes per severity (default: all)"
    )
    p.add_argument("--out", type=Path, default=default_out("report"), metavar="DIR",
                   help="output folder (default: runs/report; the records of docs/learned.md were "
                        "written with --out docs/learned)")  # fmt: skip
    p.add_argument("--name", default="results", metavar="STEM",
                   help="write DIR/STEM.md and DIR/STEM.json (default: results)")  # fmt: skip
    p.add_argument(
        "--curves",
        type=Path,
        metavar="PNG",
        help="learning-curve figure of every seed of every group (default: none)",
    )
    p.add_argument("--preset", choices=controllers.PRESETS,
                   help="gain preset of the sliding-mode rows (default: the suite's conditions, as the bench)")  # fmt: skip
    return p


def _main(argv: list[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    groups = _groups(a.group)
    kw: dict[str, Any] = {}
    dist: dict[str, Any] = {}
    if a.config:
        dist = load_config(a.config).env
        kw = evaluation_env_kwargs(dist)
    if a.env_kwargs is not None:
        kw = dict(a.env_kwargs)
    suite = (
        draw_suite(dist or kw, a.unseen, UNSEEN_SEED_BASE, "unseen")
        if a.unseen
        else ev.load_suite(a.suite)
    )
    if a.episodes:
        suite = ev.select(suite, per_severity=a.episodes)
    rows: list[dict[str, Any]] = []
    for label, runs in groups.items():
        res = [ev.run_suite(load(r), suite, batched=True, env_kwargs=kw) for r in runs]
        rows += pooled_rows(res, label)
        print(f"{label}: {len(runs)} runs", file=sys.stderr)
    conditions = kw.get("conditions", suite.get("conditions", "realistic"))
    preset = a.preset or ("ideal" if conditions == "ideal" else "realistic")
    for name in a.smc:
        smc = ev.run_suite(
            controllers.make(name, preset=preset), suite, batched=True, env_kwargs=kw
        )
        rows += pooled_rows([smc], name)
    rows.sort(key=lambda r: ev.SEVERITIES.index(r["severity"]))
    md = pooled_markdown(rows)
    where = f"unseen ({a.unseen} per severity, seeds {UNSEEN_SEED_BASE}+)" if a.unseen else a.suite
    head = f"Suite: {where}; env arguments: `{json.dumps(kw)}`; sliding-mode preset `{preset}`\n\n"
    print(head + md)
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / f"{a.name}.md").write_text(head + md)
    (a.out / f"{a.name}.json").write_text(
        json.dumps({"suite": suite.get("name"), "env_kwargs": kw, "rows": rows}, indent=1)
    )
    if a.curves is not None and groups:
        curves(groups, a.curves)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
