"""Scores training runs or saved models with the bench's metrics: ``python -m hsv_env.evaluate``.

    python -m hsv_env.evaluate RUN_DIR_OR_ZIP [RUN2 ...] [--suite public] [--env-kwargs JSON]
                               [--episodes N] [--unseen N] [--name LABEL] [--out DIR]

Each argument is anything [`hsv_env.policies.load`][hsv_env.policies.load] takes: a training run directory (its
``best_model.zip``), a saved model ``.zip`` (final, best or a checkpoint, with its sidecar) or a
packaged policy name. The model acts with its own frame history, features, residual base and
normalisation. Episodes run on the Rust batch ([`hsv_env.evaluation.evaluate_policies`][hsv_env.evaluation.evaluate_policies]).

Several arguments are several seeds of one configuration: their results are pooled, and the
intervals are bootstrap intervals over seeds × episodes: episodes resampled, the same for every
seed, every seed kept (docs/benchmark.md §4, through [`hsv_env.analysis.statistics`][hsv_env.analysis.statistics]). Arguments whose
policies differ in anything but their weights (the algorithm, the frame history, the features,
the residual base and its gains, the training env) are not seeds of one configuration and are
refused; score them one by one, or side by side with
``python -m hsv_env.bench --policy A --policy B``.

- ``--suite``: a packaged suite name or a suite JSON (default ``public``);
- ``--unseen N``: instead of a shipped suite, N episodes per severity drawn from the policy's
  training distribution (its env kwargs, or ``--env-kwargs``) with seeds
  ``UNSEEN_SEED_BASE + 1000·severity_index + k``, disjoint from every shipped suite and from
  training validation;
- ``--env-kwargs``: JSON of env arguments for the evaluation env (default: the structural part of
  the training env's arguments stored with the model, [`hsv_env.evaluation.STRUCTURAL_KEYS`][hsv_env.evaluation.STRUCTURAL_KEYS], so a run trained
  with ``observe_shift`` or ``substeps`` is evaluated under them; a suite's episode options fix
  every drawn quantity);
- ``--episodes N``: at most N episodes per severity;
- ``--out DIR``: write ``results.json`` (rows) and ``episodes.csv`` (every episode's metrics
  with its ``fault_kind``, ``fault_surface`` and ``delay``) there.

Inference runs on one torch thread (the bench's setting: small networks on a batch, beside the
Rust pool); a line per target on stderr says how far it is.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path
from typing import Any

from .. import evaluation as ev
from ..policies import resolve
from ..suites import MAX_PER_GROUP
from ._common import (
    ArgumentParser,
    HelpFormatter,
    Outputs,
    UsageError,
    bounded,
    json_value,
    run,
    writable_file,
)


def check_one_configuration(targets: list[str]) -> None:
    """A [`UsageError`][hsv_env.cli._common.UsageError] unless every target is a seed of one configuration: the same
    algorithm and policy configuration in their sidecars (only the weights differ)."""
    first: tuple[str, Any] | None = None
    for t in targets:
        _, entry = resolve(t)
        key = {"algorithm": str(entry.get("algorithm", "PPO")).upper(),
               "policy_config": entry.get("policy_config")}  # fmt: skip
        if first is None:
            first = (t, key)
            continue
        field = config_difference(first[1], key)
        if field is not None:
            raise UsageError(
                f"{t} and {first[0]} are not seeds of one configuration ({field} differs: "
                f"{_at(first[1], field)!r} against {_at(key, field)!r}), so they cannot be pooled; "
                "evaluate them one at a time or side by side with "
                "python -m hsv_env.bench --policy A --policy B"
            )


def _at(d: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        d = d.get(part) if isinstance(d, dict) else None
    return d


def config_difference(a: Any, b: Any, where: str = "") -> str | None:
    """The first dotted key in which two policy configurations differ, or None; a key that is
    ``None`` on one side and absent on the other (an unset option, such as ``"action": null``
    of a sidecar written before that option existed) is no difference."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b), key=str):
            field = config_difference(a.get(k), b.get(k), f"{where}.{k}" if where else str(k))
            if field is not None:
                return field
        return None
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return None if list(a) == list(b) else (where or "the configuration")
    return None if a == b else (where or "the configuration")


def main(argv: list[str] | None = None) -> int:
    """The command; a user error prints one line and returns 2 (see [`hsv_env.cli._common`][hsv_env.cli._common])."""
    return run("python -m hsv_env.evaluate", _main, argv)


def _main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m hsv_env.evaluate", description=__doc__,
                                formatter_class=HelpFormatter, allow_abbrev=False)  # fmt: skip
    p.add_argument("targets", nargs="+", help="run directories, model .zip files or packaged policy names; "
                   "several = seeds of one configuration, pooled")  # fmt: skip
    p.add_argument("--suite", default="public", metavar="NAME|JSON",
                   help="packaged suite name or suite JSON file")  # fmt: skip
    p.add_argument("--env-kwargs", default=None, metavar="JSON",
                   help="env arguments as a JSON object (default: the structural part of the model's "
                   "training env arguments)")  # fmt: skip
    p.add_argument("--episodes", type=int, metavar="N",
                   help="at most N episodes per severity (default: all)")  # fmt: skip
    p.add_argument("--unseen", type=int, metavar="N",
                   help="N episodes per severity drawn from the training distribution (seeds "
                   f"{ev.UNSEEN_SEED_BASE}+) instead of --suite (default: off)")  # fmt: skip
    p.add_argument("--name", help="label of the rows (default: the target's name, or 'pooled')")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="directory for results.json and episodes.csv (default: print only)")  # fmt: skip
    a = p.parse_args(argv)
    env_kwargs = None if a.env_kwargs is None else json_value(a.env_kwargs, "--env-kwargs")
    if env_kwargs is not None and not isinstance(env_kwargs, dict):
        raise UsageError("--env-kwargs: expected a JSON object")
    if a.episodes is not None:
        bounded(a.episodes, "--episodes", 1, MAX_PER_GROUP)
    if a.unseen is not None:
        bounded(a.unseen, "--unseen", 1, MAX_PER_GROUP)
    if a.out is not None:  # checked before anything is flown
        if a.out.exists() and not a.out.is_dir():
            raise UsageError(f"--out: {a.out} is not a directory")
        for name in ("results.json", "episodes.csv"):
            writable_file(a.out / name, "--out")
    if len(a.targets) > 1:
        check_one_configuration(a.targets)
    rows, results = ev.evaluate_policies(
        a.targets, a.suite, env_kwargs, a.episodes, a.unseen, a.name,
        progress=lambda line: print(line, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(ev.pooled_markdown(rows))
    if a.out is not None:
        with Outputs() as out:
            out.path(a.out / "results.json", "--out").write_text(json.dumps(rows, indent=1))
            with out.path(a.out / "episodes.csv", "--out").open("w", newline="") as f:
                w = csv.writer(f)
                keys = list(results[0][0].metrics)
                w.writerow(["target", "id", "severity", *ev.FAULT_FIELDS, "success", "steps",
                            "termination_reason", *keys])  # fmt: skip
                for t, rs in zip(a.targets, results, strict=True):
                    for r in rs:
                        w.writerow([t, r.id, r.severity, *[getattr(r, k) for k in ev.FAULT_FIELDS],
                                    r.success, r.steps, r.termination_reason or "",
                                    *[r.metrics[k] for k in keys]])  # fmt: skip
        print(f"wrote {a.out}/results.json, episodes.csv", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
