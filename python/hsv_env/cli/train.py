"""One training run: ``python -m hsv_env.train`` (``hsv-env train``).

The run itself is [`hsv_env.train.ppo.run`][hsv_env.train.ppo.run] (the library); this command parses the options,
checks the configuration (one line naming the key on a bad one) and prints the run's summary.
"""

from __future__ import annotations

import json
import sys

from ..policies import PACKAGED
from ..train.ppo import DEFAULT_CONFIG, VALIDATION_SEED_BASE, as_config, run
from ._common import ArgumentParser, HelpFormatter
from ._common import run as run_command


def main(argv: list[str] | None = None) -> int:
    """The command; a configuration or argument error prints one line and returns 2."""
    return run_command("python -m hsv_env.train", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(
        prog="python -m hsv_env.train", description="Train PPO (or SAC) on HSVCentroid-v0",
        formatter_class=HelpFormatter,
    )  # fmt: skip
    p.add_argument("--config", default=str(DEFAULT_CONFIG), metavar="YAML",
                   help="training configuration (train/README.md lists them)")  # fmt: skip
    p.add_argument("--out", default="runs/ppo", metavar="DIR",
                   help="run directory (model, checkpoints, metadata.json, TensorBoard logs)")  # fmt: skip
    p.add_argument("--timesteps", type=int, metavar="N",
                   help="total env steps (default: the config's)")  # fmt: skip
    p.add_argument("--seed", type=int, help="training seed (default: the config's)")
    p.add_argument("--eval-freq", type=int, metavar="N",
                   help="env steps between validations on episodes drawn from the training "
                        f"distribution, seeds {VALIDATION_SEED_BASE}+ (default: the config's)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--export", metavar="NAME",
                   help=f"copy the best model into the package as NAME ({', '.join(PACKAGED)}) "
                        "(default: no export)")  # fmt: skip
    a = p.parse_args(argv)
    as_config(a.config)  # the whole configuration checked before anything is built
    meta = run(a.config, a.out, a.timesteps, a.seed, not a.no_progress, a.eval_freq, a.export)
    print(json.dumps({k: meta[k] for k in ("timesteps", "wall_time_s", "env_steps_per_s",
                                           "env_time_share", "best")}, indent=2))  # fmt: skip
    print(next_steps(a.out, meta), file=sys.stderr)
    return 0


def next_steps(out: str, meta: dict) -> str:
    """Where a run saved and what to run next (score it, beside the shipped entries)."""
    best = meta.get("best", {})
    return (
        f"saved {out}/best_model.zip (the best validation checkpoint: step {best.get('timesteps')}, "
        f"success {100 * float(best.get('success_rate', float('nan'))):.0f} %), "
        f"{out}/final_model.zip and {out}/metadata.json (the learning curve)\n"
        f"next: python -m hsv_env.evaluate {out}    # the public suite, one line per severity\n"
        f"      python -m hsv_env.bench --policy {out} --episodes 25 --out runs/bench_mine"
        "    # paired against TSMC beside every entry\n"
        f'      or in Python: hsv_env.evaluation.compare(hsv_env.policies.load({out!r}), "public")'
    )
