"""The tuning split of docs/benchmark.md §3.3: tuning contexts, and the gain tuner of the
sliding-mode presets.

**Tuning contexts.** ``with tuning(): ...`` marks code that chooses something (gains,
hyperparameters, checkpoints, seeds). While one is active, the suite runners of
[`hsv_env.evaluation`][hsv_env.evaluation] refuse every episode whose seed is not a tuning seed
(≥ `hsv_env.suites.TUNING_SEED_MIN`: the ``tune`` split, the training validation), and
[`hsv_env.evaluation.load_suite`][hsv_env.evaluation.load_suite] refuses the shipped suites by name or path: a shipped suite
is a test set. ``python -m hsv_env.train``, ``python -m hsv_env.train.tune`` and [`tune_gains`][hsv_env.tuning.tune_gains] run inside one.

**Gain tuner.** [`tune_gains`][hsv_env.tuning.tune_gains] retunes a sliding-mode controller's ``realistic`` preset on
the ``tune`` split by coordinate descent: each gain in turn is multiplied by each of
``factors``, a candidate is kept when it lowers the score (the mean ``rms_after_onset`` over
the tuning episodes plus [`FAILURE_PENALTY`][hsv_env.tuning.FAILURE_PENALTY] °/s per failed episode) and passes the 1.5×
gain-margin rule of ``src/controllers/tsmc.rs``: with k1 and λ (INDI: K) multiplied by 1.5 it
fails on no more tuning episodes than at its own gains, and its score stays finite.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import controllers, rollout
from .errors import InvalidInputError
from .suites import SUITES, active, build, check_episodes, check_suite_name, tuning

#: Score penalty of a failed episode (°/s added to the mean error, per failed episode's share).
FAILURE_PENALTY = 10.0
#: Gain-margin rule: k1 and λ scaled by this must not add failures.
MARGIN = 1.5
#: Prefixes of the loop gains the margin rule scales: TSMC's k1 and λ, INDI's K.
MARGIN_KEYS = ("k1_", "lambda_", "k_")
#: The two-loop attitude controllers' (docs/attitude.md): the outer loop's gains.
OUTER_MARGIN_KEYS = ("outer_k_", "outer_k2_")
#: Multiplicative steps of the coordinate descent.
FACTORS = (0.5, 0.7, 1.4, 2.0)


# --------------------------------------------------------------------------- gain tuner
def tuning_episodes(per_severity: int | None = None, suite: str = "tune") -> dict[str, Any]:
    """A tuning split (``tune``, or the attitude task's ``attitude_tune``; never a shipped
    suite) of `hsv_env.suites.SUITES`, drawn deterministically."""
    if suite not in SUITES or SUITES[suite].shipped:
        raise InvalidInputError(f"suite: {suite!r} is not a tuning split of hsv_env.suites.SUITES")
    return build(suite, per_severity)


def score(results: Sequence[Any]) -> dict[str, float]:
    """Mean ``rms_after_onset`` (°/s; the attitude task's ``angle_rms_after_onset``, °),
    failures and the tuning score of a set of episode results."""
    key = (
        "angle_rms_after_onset"
        if results and "angle_rms_after_onset" in results[0].metrics
        else "rms_after_onset"
    )
    rms = np.array([r.metrics[key] for r in results], dtype=np.float64)
    fails = sum(not r.success for r in results)
    mean = float(np.nanmean(rms)) if np.isfinite(rms).any() else float("inf")
    return {"rms": mean, "failures": float(fails),
            "score": mean + FAILURE_PENALTY * fails / max(len(results), 1)}  # fmt: skip


def _margin_gains(base: Mapping[str, float], gains: Mapping[str, float]) -> dict[str, float]:
    outer = any(k.startswith("outer_") for k in base)  # a two-loop controller: its outer loop
    keys = [k for k in base if k.startswith(OUTER_MARGIN_KEYS if outer else MARGIN_KEYS)]
    return {**gains, **{k: MARGIN * gains.get(k, base[k]) for k in keys}}


def tune_gains(
    name: str,
    keys: Sequence[str],
    per_severity: int = 100,
    factors: Sequence[float] = FACTORS,
    rounds: int = 1,
    start: Mapping[str, float] | None = None,
    log: Any = None,
    suite_name: str = "tune",
) -> dict[str, Any]:
    """Coordinate descent of the ``realistic`` preset of controller ``name`` over ``keys`` on
    the tuning split ``suite_name`` (see the module doc; a two-loop attitude controller on
    ``attitude_tune``, its margin rule on the outer gains). Returns the start and final gains,
    their scores and the history of every candidate."""
    suite = tuning_episodes(per_severity, suite_name)
    base = controllers.make(name).gains()
    for k in keys:
        if k not in base:
            raise InvalidInputError(f"keys: {name} has no gain {k!r} (gains: {', '.join(base)})")
    history: list[dict[str, Any]] = []

    def evaluate(g: Mapping[str, float]) -> dict[str, float]:
        with tuning(f"the gain tuner of {name}"):
            res = rollout.run_suite(controllers.make(name, controllers.DEFAULT_PRESET, **g), suite)
        return score(res)

    def admissible(g: Mapping[str, float], s: Mapping[str, float]) -> tuple[bool, dict[str, float]]:
        m = evaluate(_margin_gains(base, g))
        return bool(m["failures"] <= s["failures"] and np.isfinite(m["score"])), m

    gains = dict(start or {})
    cur = evaluate(gains)
    ok, cur_margin = admissible(gains, cur)
    first = {"gains": dict(gains), **cur, "margin": cur_margin, "admissible": ok}
    history.append({"candidate": dict(gains), **cur, "kept": True})
    for _ in range(rounds):
        for k in keys:
            for f in factors:
                value = f * gains.get(k, base[k])
                cand = {**gains, k: value}
                try:
                    controllers.make(name, controllers.DEFAULT_PRESET, **cand)
                except InvalidInputError:
                    continue  # outside the gain's range
                s = evaluate(cand)
                keep = s["score"] < cur["score"]
                m: dict[str, float] = {}
                if keep:
                    keep, m = admissible(cand, s)
                history.append({"candidate": cand, **s, "kept": keep, "margin": m})
                if log is not None:
                    log(f"{name} {k}={value:.4g}: score {s['score']:.5f} (rms {s['rms']:.5f}, "
                        f"{int(s['failures'])} failures){' kept' if keep else ''}")  # fmt: skip
                if keep:
                    gains, cur, cur_margin = cand, s, m
    return {"controller": name, "episodes": len(suite["episodes"]), "start": first,
            "final": {"gains": gains, **cur, "margin": cur_margin}, "history": history}  # fmt: skip


__all__ = [
    "FACTORS",
    "FAILURE_PENALTY",
    "MARGIN",
    "MARGIN_KEYS",
    "OUTER_MARGIN_KEYS",
    "active",
    "check_episodes",
    "check_suite_name",
    "score",
    "tune_gains",
    "tuning",
    "tuning_episodes",
]
