"""The one registry of benchmark entries: what ``python -m hsv_env.bench`` and the campaigns fly.

An entry is a named way to build a policy for a gain preset: the shipped learned policies, every
sliding-mode controller of the Rust core (``_core.CONTROLLER_NAMES``, so a controller added to
the core shows up here without a second list, ``mpc`` included), the trim-hold reference, TSMC on
the true model ([`hsv_env.controllers.TSMCOracle`][hsv_env.controllers.TSMCOracle]) and the oracle floor of
docs/benchmark.md §4 ([`hsv_env.controllers.Oracle`][hsv_env.controllers.Oracle], the planner with privileged
information, built with the env it flies); the two privileged entries are listed in every
table, never ranked.
"""

from __future__ import annotations

import importlib
import inspect
import os
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import _core, controllers
from .errors import InvalidInputError
from .policies import PACKAGED, VARIANTS, load, metadata, variant


def policy_task(name: str) -> str:
    """The task a packaged policy was trained on (``"rate"`` or ``"attitude"``), from its
    sidecar's training env keywords (``task``, docs/attitude.md)."""
    kwargs = metadata(name)["policy"]["policy_config"].get("env_kwargs") or {}
    return str(kwargs.get("task", "rate"))


def _learned_names(task: str) -> tuple[str, ...]:
    """The packaged policies (`hsv_env.policies.PACKAGED`) of ``task``, each followed by the
    packaged variants that fly its weights (`hsv_env.policies.VARIANTS`)."""
    bases = {v: variant(v)["policy"] for v in VARIANTS}
    return tuple(
        n
        for p in PACKAGED
        if policy_task(p) == task
        for n in (p, *(v for v, b in bases.items() if b == p))
    )


#: Learned entries of the rate task: shipped policies and their packaged variants
#: (``hsv_env.policies``); they need the ``train`` extra.
LEARNED: tuple[str, ...] = _learned_names("rate")
#: Learned entries of the attitude task (HSVCentroidAttitude-v0): flown on the attitude suites.
ATTITUDE_LEARNED: tuple[str, ...] = _learned_names("attitude")
#: The learned entries of the rate task with no model-based controller inside: the packaged
#: policies whose sidecar has no residual base (a variant always flies a residual one).
BASE_FREE: tuple[str, ...] = tuple(
    n for n in LEARNED
    if n in PACKAGED and metadata(n)["policy"]["policy_config"].get("residual") is None
)  # fmt: skip
#: Sliding-mode entries, in the core's order.
SLIDING_MODE: tuple[str, ...] = tuple(_core.CONTROLLER_NAMES)
#: The oracle floor: the planner with privileged information.
ORACLE: str = _core.ORACLE_NAME
#: TSMC on the true model (privileged: listed, never ranked).
TSMC_ORACLE: str = _core.TSMC_ORACLE_NAME
#: The zero-input reference.
TRIM_HOLD = "trim_hold"
#: The default reference of the paired comparisons.
REFERENCE = "tsmc"

#: Display names (an entry without one shows its name).
LABELS: dict[str, str] = {
    "ppo": "PPO", "ppo_residual": "PPO residual",
    "ppo_residual_small": "PPO residual (small authority)",
    "ppo_residual_faults": "PPO residual (faults)", "student": "student (distilled oracle)",
    "attitude_residual": "PPO residual (INDI two-loop base)",
    "attitude_student": "student (distilled attitude oracle)",
    "tsmc": "TSMC", "tsmc_rbf": "TSMC+RBFNN",
    "tsmc_rbf_fixed": "TSMC+RBF (fixed)", "tsmc_smdo": "TSMC+SMDO", "trim_hold": "trim hold",
    "indi": "INDI", "mpc": "MPC (nominal model)", "oracle": "oracle (planner, privileged)",
    "tsmc_oracle": "TSMC, true model (privileged)",
}  # fmt: skip


@dataclass(frozen=True)
class Entry:
    """A bench entry: its name, kind (``learned``, ``sliding_mode``, ``baseline``, ``floor``
    or ``privileged``: the last two are listed, never ranked) and how to build its policy."""

    name: str
    kind: str
    build: Callable[[str, str | None], Any]

    @property
    def label(self) -> str:
        return LABELS.get(self.name, self.name)

    @property
    def ranked(self) -> bool:
        return self.kind not in ("floor", "privileged")


def _learned(name: str) -> Callable[[str, str | None], Any]:
    def build(preset: str, policy: str | None) -> Any:
        return load(policy if name == "ppo" and policy is not None else name)

    return build


def _sliding(name: str) -> Callable[[str, str | None], Any]:
    def build(preset: str, policy: str | None) -> Any:
        return controllers.make(name, preset=preset)

    return build


def _oracle(preset: str, policy: str | None) -> Any:
    return controllers.Oracle()


def _tsmc_oracle(preset: str, policy: str | None) -> Any:
    return controllers.TSMCOracle(preset=preset)


def _trim_hold(preset: str, policy: str | None) -> Any:
    return controllers.TrimHold()


#: Every entry, in table order: learned, sliding-mode, trim hold, TSMC on the true model, then
#: the oracle floor.
ENTRIES: dict[str, Entry] = {
    **{n: Entry(n, "learned", _learned(n)) for n in LEARNED},
    **{n: Entry(n, "sliding_mode", _sliding(n)) for n in SLIDING_MODE},
    TRIM_HOLD: Entry(TRIM_HOLD, "baseline", _trim_hold),
    TSMC_ORACLE: Entry(TSMC_ORACLE, "privileged", _tsmc_oracle),
    ORACLE: Entry(ORACLE, "floor", _oracle),
}
NAMES: tuple[str, ...] = tuple(ENTRIES)

#: The attitude task's entries (HSVCentroidAttitude-v0, docs/attitude.md): the two-loop
#: controllers of the core (``_core.TWO_LOOP_NAMES``: terminal-sliding-mode then proportional
#: outer law over each inner rate controller), flown on the ``attitude`` suites only.
TWO_LOOP: tuple[str, ...] = tuple(_core.TWO_LOOP_NAMES)
#: The reference of the attitude suites' paired comparisons: TSMC two-loop.
ATTITUDE_REFERENCE = "attitude:tsmc"
_INNER_LABELS = {"tsmc": "TSMC", "tsmc_rbf": "TSMC+RBFNN", "tsmc_smdo": "TSMC+SMDO", "indi": "INDI",
                 "mpc": "MPC"}  # fmt: skip
for _n in TWO_LOOP:
    _law, _inner = _n.split(":")
    LABELS[_n] = (
        f"{_INNER_LABELS.get(_inner, _inner)} two-loop ({'TSM' if _law == 'attitude' else 'P'} outer)"
    )
ATTITUDE_ENTRIES: dict[str, Entry] = {
    **{n: Entry(n, "learned", _learned(n)) for n in ATTITUDE_LEARNED},
    **{n: Entry(n, "sliding_mode", _sliding(n)) for n in TWO_LOOP},
}
#: The two-loop entry over the planner (``attitude_p:mpc``: the planner on the nominal model under
#: the proportional outer loop, docs/attitude.md).
ATTITUDE_PLANNER: str = _core.TWO_LOOP_NAMES[-1]
#: The two-loop entries with a sliding-mode or INDI inner loop (every two-loop entry but the
#: planner's): the candidates of the attitude suites' paired reference.
ATTITUDE_NAMES: tuple[str, ...] = tuple(n for n in TWO_LOOP if n != ATTITUDE_PLANNER)
#: The attitude entries a bench flies by default: the learned policies of the attitude task, the
#: two-loop entries, the planner's, and the oracle floor (the planner on the true plant and the
#: angle objective, listed, never ranked: the excess over it is the room left to win).
ATTITUDE_DEFAULT: tuple[str, ...] = (*ATTITUDE_LEARNED, *ATTITUDE_NAMES, ATTITUDE_PLANNER, ORACLE)


def make(name: str, preset: str = "realistic", policy: str | None = None) -> Any:
    """The policy of entry ``name`` (sliding-mode gains of ``preset``; ``policy``: the ``ppo``
    entry's run dir, model or packaged name), of the rate task or the attitude task."""
    entry = ENTRIES.get(name) or ATTITUDE_ENTRIES.get(name)
    if entry is None:
        raise InvalidInputError(
            f"entry: {name!r} is not one of {', '.join(NAMES + ATTITUDE_NAMES)}"
        )
    return entry.build(preset, policy)


def label(name: str) -> str:
    return LABELS.get(name, name)


def _imported(spec: str) -> Any:
    """The object ``module:attr`` names (a class: its no-argument instance)."""
    module, _, attr = spec.partition(":")
    try:
        try:
            obj: Any = importlib.import_module(module)
        except ModuleNotFoundError as e:
            if e.name != module.split(".")[0] or os.getcwd() in sys.path:
                raise
            sys.path.insert(0, os.getcwd())  # a module of one's own, beside the command (hsv-env)
            obj = importlib.import_module(module)
    except ImportError as e:
        raise InvalidInputError(
            f"policy: {spec!r}: cannot import module {module!r} ({e})"
        ) from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise InvalidInputError(f"policy: {spec!r}: module {module!r} has no {attr!r}")
        obj = getattr(obj, part)
    if inspect.isclass(obj):
        obj = obj()
    if not callable(obj):
        raise InvalidInputError(f"policy: {spec!r} is not callable (a policy is obs -> action)")
    return obj


def is_import_spec(spec: str) -> bool:
    """Whether ``spec`` reads ``module:callable`` (dotted names on both sides, no path)."""
    ident = r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*"
    return re.fullmatch(f"{ident}:{ident}", spec) is not None and not Path(spec).exists()


def resolve(spec: Any, preset: str = "realistic") -> Any:
    """The policy a user names: a callable ``obs -> action`` as it is; an entry name of
    `NAMES` (sliding-mode gains of ``preset``); ``"module:callable"``, the object that
    names, imported (a class: its no-argument instance); else a training run directory, a model
    ``.zip`` with its sidecar or a packaged policy name ([`hsv_env.policies.load`][hsv_env.policies.load])."""
    if callable(spec) and not isinstance(spec, (str, Path)):
        return spec
    if not isinstance(spec, (str, Path)):
        raise InvalidInputError(
            f"policy: expected a callable, an entry name, 'module:callable' or a path, got {spec!r}"
        )
    text = str(spec)
    if text in ENTRIES:
        return make(text, preset)
    if is_import_spec(text):
        return _imported(text)
    return load(text)
