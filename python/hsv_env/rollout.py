"""Flying a policy through a suite's episodes: the metrics of docs/benchmark.md §4, the suite
files and the runners ([`hsv_env.evaluation`][hsv_env.evaluation] re-exports every name, and adds the
tables, the scoring of trained models and the paired comparison).

A *policy* is a callable ``obs -> action`` (normalised [δa, δe, δr]/20°) with an optional
``reset()`` called at the start of every episode. A policy with ``for_env(env)`` (the oracle,
[`hsv_env.controllers.Oracle`][hsv_env.controllers.Oracle]) is built with the env it flies: the runners call it with
their env or batch. Inside a tuning context (`hsv_env.tuning`) the runners refuse every
episode that is not a tuning episode. For the batched runner a policy may offer
``batched(n)``, returning an object with ``reset()`` and ``__call__(obs[n, dim]) -> actions[n, 3]``;
otherwise a policy marked ``stateless = True`` is called on the whole batch, and any other policy
is deep-copied once per sub-env.

Per episode, with e_i(t) = ω_i − ω_ref,i in °/s from the TRUE rates (``info["rate_error"]``,
never the measured ones) over the steps flown (k = 1..N):

- ``rms_p``, ``rms_q``, ``rms_r``: RMS of e_i; ``rms``: RMS of |e| (the vector norm);
- ``rms_after_onset``: RMS of |e| over the steps with t ≥ t0, the shift onset (what the shift
  does, without the start); the whole episode when there is no shift (nominal) and, **choice**,
  for an episode that left the envelope before its onset (so that such a failure keeps its large
  error in every mean instead of dropping out as undefined); ``rms_after_onset_p``, ``_q``,
  ``_r``: the RMS of e_i over the same steps (the per-axis figures of the faults tables,
  docs/benchmark.md §3.2);
- ``iae_p``, ``iae_q``, ``iae_r``: Σ |e_i| Δt (deg);
- ``peak_error_after_onset_p``, ``_q``, ``_r``: max |e_i| over t ≥ t0 (over the steps flown
  when there is no shift or the episode ended before its onset);
- ``control_variation``: mean over steps of Σ_i |u_k − u_{k−1}| in degrees, u the applied
  (clipped) virtual deflection, u_0 the trim at reset;
- ``saturation``: fraction of steps in which a commanded surface (δe ± δa, δr) is at ±20°;
- ``success``: the episode ran its full length without leaving the envelope.

Each [`EpisodeResult`][hsv_env.evaluation.EpisodeResult] also names its episode's fault kind, faulty surface (``"none"``
without a fault) and transport delay (control steps), the columns ``fault_kind``,
``fault_surface`` and ``delay`` of the bench's ``episodes.csv``, to group by.

A suite result gives, per severity, the success rate and, for every metric, the mean, the IQM
and the 95th percentile with 95 % bootstrap intervals of the mean and the IQM
([`hsv_env.analysis.statistics`][hsv_env.analysis.statistics], docs/benchmark.md §4); failed episodes keep their metrics over the
steps flown.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .envs import HSVCentroidEnv
from .errors import InvalidInputError
from .files import read_text
from .observation import PREVIOUS_ACTION
from .options import SEVERITIES
from .suites import check_episodes, check_suite_name

DT = _core.CONTROL_PERIOD_S
METRICS = (
    "rms", "rms_after_onset", "rms_after_onset_p", "rms_after_onset_q", "rms_after_onset_r", "rms_p", "rms_q", "rms_r", "iae_p", "iae_q", "iae_r",
    "peak_error_after_onset_p", "peak_error_after_onset_q", "peak_error_after_onset_r",
    "control_variation", "saturation",
)  # fmt: skip
TERMINATION_REASONS = tuple(_core.TERMINATION_REASONS)
#: The attitude task's env (docs/attitude.md): its suites name it as their ``env_id``.
ATTITUDE_ENV_ID = "HSVCentroidAttitude-v0"
#: Metrics of the attitude task (docs/attitude.md), with e = [α − α_ref, β − β_ref, μ − μ_ref]
#: in degrees from the TRUE angles and the weights w = ``_core.ANGLE_ERROR_WEIGHTS`` (1, 4,
#: 0.25): ``angle_rms_after_onset`` is the RMS of |w ⊙ e| over t ≥ t0 (the rate task's onset
#: rule), ``angle_rms_after_onset_alpha``, ``_beta``, ``_mu`` the unweighted RMS of each axis
#: over the same steps, ``angle_rms`` the RMS of |w ⊙ e| over the whole episode, ``effort`` the
#: mean of a² (the normalised action, over axes and steps), and the rate task's
#: ``control_variation`` and ``saturation``.
ATTITUDE_METRICS = (
    "angle_rms_after_onset", "angle_rms_after_onset_alpha", "angle_rms_after_onset_beta",
    "angle_rms_after_onset_mu", "angle_rms", "effort", "control_variation", "saturation",
)  # fmt: skip
ANGLE_ERROR_WEIGHTS = np.asarray(_core.ANGLE_ERROR_WEIGHTS, dtype=np.float64)


def is_attitude(env_kwargs: Mapping[str, Any] | None) -> bool:
    """Whether env keywords fly the attitude task (``task="attitude"``)."""
    return (env_kwargs or {}).get("task") == "attitude"


def episode_steps(env_kwargs: Mapping[str, Any] | None) -> int:
    """The episode length of the task these env keywords fly (control steps)."""
    return _core.ATTITUDE_EPISODE_STEPS if is_attitude(env_kwargs) else _core.MAX_EPISODE_STEPS


# --------------------------------------------------------------------------- suites
def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), or the platform's processor or machine string:
    what a figure or a timing states beside the command that made it."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform

    return platform.processor() or platform.machine() or "unknown CPU"


def load_suite(suite: str | Path | dict = "public") -> dict[str, Any]:
    """A suite by packaged name (``"public"``), by path to a JSON file, or as a dict; checked
    ([`check_suite`][hsv_env.evaluation.check_suite]). A missing, corrupt or malformed suite raises
    [`InvalidInputError`][hsv_env.errors.InvalidInputError] naming it."""
    if isinstance(suite, dict):
        return check_suite(suite, "suite")
    p = Path(suite)
    if p.suffix == ".json" and p.resolve().parent == Path(__file__).resolve().parent / "suites":
        check_suite_name(p.stem)  # a shipped suite by path
    elif p.suffix != ".json":
        check_suite_name(str(suite))
    if p.suffix == ".json" or p.exists() or len(p.parts) > 1:
        if not p.exists():
            raise InvalidInputError(f"suite: no such file {p}")
        text, where = read_text(p, "suite"), str(p)  # a regular file, bounded
    else:
        res = resources.files("hsv_env.suites").joinpath(f"{suite}.json")
        if not res.is_file():
            names = sorted(
                f.name[:-5]
                for f in resources.files("hsv_env.suites").iterdir()
                if f.name.endswith(".json")
            )
            raise InvalidInputError(
                f"suite: no packaged suite {str(suite)!r} (packaged: {', '.join(names)}; or give a .json path)"
            )
        text, where = res.read_text(), f"packaged suite {suite!r}"
    try:
        data = json.loads(text)
    except RecursionError:
        raise InvalidInputError(f"suite: {where}: JSON nested too deeply") from None
    except json.JSONDecodeError as e:
        raise InvalidInputError(f"suite: {where} is not valid JSON ({e})") from None
    return check_suite(data, where)


def check_suite(data: Any, where: str = "suite") -> dict[str, Any]:
    """``data`` if it has the suite schema (a dict whose ``episodes`` is a non-empty list of
    dicts with ``id`` (a string, each once), ``severity`` and ``options``), else an
    ``InvalidInputError``."""
    eps = data.get("episodes") if isinstance(data, dict) else None
    if not isinstance(eps, list) or not eps:
        raise InvalidInputError(f"suite: {where} has no list 'episodes' (wrong schema)")
    seen: set[str] = set()
    for i, ep in enumerate(eps):
        if not isinstance(ep, dict) or not {"id", "severity", "options"} <= set(ep):
            raise InvalidInputError(
                f"suite: episode {i} of {where} lacks 'id', 'severity' or 'options' (wrong schema)"
            )
        if not isinstance(ep["id"], str) or ep["id"] in seen:
            raise InvalidInputError(
                f"suite: episode {i} of {where}: id {ep['id']!r:.60} is "
                + ("not a string" if not isinstance(ep["id"], str) else "given twice")
            )
        seen.add(ep["id"])
        if ep["severity"] not in SEVERITIES or not isinstance(ep["options"], dict):
            raise InvalidInputError(f"suite: episode {i} of {where} has a bad severity or options")
    check_episodes(eps, where)
    return data


def select(
    suite: dict[str, Any],
    severities: Iterable[str] | None = None,
    per_severity: int | None = None,
) -> dict[str, Any]:
    """A sub-suite: the given severities and at most ``per_severity`` episodes of each group
    (the suite's ``group_key``: the severity, or the fault kind of the ``faults`` suite)."""
    sev = set(severities) if severities is not None else set(SEVERITIES)
    key = suite.get("group_key", "severity")
    counts: dict[str, int] = {}
    eps = []
    for ep in suite["episodes"]:
        if ep["severity"] not in sev:
            continue
        g = ep.get(key, ep["severity"])
        if per_severity is not None and counts.get(g, 0) >= per_severity:
            continue
        counts[g] = counts.get(g, 0) + 1
        eps.append(ep)
    return {**suite, "episodes": eps}


# --------------------------------------------------------------------------- metrics
@dataclass
class EpisodeResult:
    """Metrics of one episode plus, optionally, its time history, and the episode's fault
    (kind, faulty surface: ``"none"`` without a fault) and transport delay (control steps)."""

    id: str
    severity: str
    success: bool
    steps: int
    termination_reason: str | None
    metrics: dict[str, float]
    trajectory: dict[str, np.ndarray] | None = field(default=None, repr=False)
    fault_kind: str = "none"
    fault_surface: str = "none"
    delay: int = 0


#: The fields of [`EpisodeResult`][hsv_env.evaluation.EpisodeResult] that name an episode's fault and delay (the columns of
#: ``episodes.csv`` to group by).
FAULT_FIELDS = ("fault_kind", "fault_surface", "delay")


def fault_fields(options: Mapping[str, Any]) -> dict[str, Any]:
    """``fault_kind``, ``fault_surface`` (``"none"`` without a fault) and ``delay`` of an
    episode's resolved options (``info["scenario"]``; defaults where the options name none)."""
    f = options.get("fault") or {}
    kind = str(f.get("kind", "none"))
    surface = str(f.get("surface", "right_elevon")) if kind != "none" else "none"
    return {"fault_kind": kind, "fault_surface": surface, "delay": int(options.get("delay", 0))}


def episode_metrics(
    rate_error_rad: np.ndarray,
    actions: np.ndarray,
    action0: np.ndarray,
    t: np.ndarray,
    onset: float | None,
) -> dict[str, float]:
    """docs/benchmark.md §4 metrics from per-step rate errors [rad/s] and applied actions."""
    e = np.degrees(np.asarray(rate_error_rad, dtype=np.float64))
    n = len(e)
    if n == 0:
        return {m: float("nan") for m in METRICS}
    out: dict[str, float] = {"rms": float(np.sqrt(np.mean(np.sum(e**2, axis=1))))}
    after = np.asarray(t) >= (onset if onset is not None else -math.inf)
    if not after.any():
        after = np.ones(n, dtype=bool)
    out["rms_after_onset"] = float(np.sqrt(np.mean(np.sum(e[after] ** 2, axis=1))))
    for i, ax in enumerate("pqr"):
        out[f"rms_after_onset_{ax}"] = float(np.sqrt(np.mean(e[after, i] ** 2)))
    for i, ax in enumerate("pqr"):
        out[f"rms_{ax}"] = float(np.sqrt(np.mean(e[:, i] ** 2)))
        out[f"iae_{ax}"] = float(np.sum(np.abs(e[:, i])) * DT)
        out[f"peak_error_after_onset_{ax}"] = float(np.max(np.abs(e[after, i])))
    u = np.clip(np.asarray(actions, dtype=np.float64), -1, 1) * 20.0
    prev = np.vstack([np.asarray(action0, dtype=np.float64)[None, :] * 20.0, u[:-1]])
    out["control_variation"] = float(np.mean(np.sum(np.abs(u - prev), axis=1)))
    a = u / 20.0
    surf = np.stack([a[:, 1] + a[:, 0], a[:, 1] - a[:, 0], a[:, 2]], axis=1)
    out["saturation"] = float(np.mean(np.any(np.abs(surf) >= 1.0 - 1e-9, axis=1)))
    return out


def attitude_episode_metrics(
    angle_error_rad: np.ndarray,
    actions: np.ndarray,
    action0: np.ndarray,
    t: np.ndarray,
    onset: float | None,
) -> dict[str, float]:
    """The attitude task's metrics (``ATTITUDE_METRICS``) from per-step true angle errors
    [rad] and applied actions."""
    e = np.degrees(np.asarray(angle_error_rad, dtype=np.float64))
    n = len(e)
    if n == 0:
        return {m: float("nan") for m in ATTITUDE_METRICS}
    ew = e * ANGLE_ERROR_WEIGHTS
    after = np.asarray(t) >= (onset if onset is not None else -math.inf)
    if not after.any():
        after = np.ones(n, dtype=bool)
    out = {"angle_rms_after_onset": float(np.sqrt(np.mean(np.sum(ew[after] ** 2, axis=1))))}
    for i, ax in enumerate(("alpha", "beta", "mu")):
        out[f"angle_rms_after_onset_{ax}"] = float(np.sqrt(np.mean(e[after, i] ** 2)))
    out["angle_rms"] = float(np.sqrt(np.mean(np.sum(ew**2, axis=1))))
    a = np.clip(np.asarray(actions, dtype=np.float64), -1, 1)
    out["effort"] = float(np.mean(a**2))
    rate = episode_metrics(np.zeros_like(e), actions, action0, t, onset)
    out["control_variation"] = rate["control_variation"]
    out["saturation"] = rate["saturation"]
    return out


def _onset(options: dict[str, Any]) -> float | None:
    sh = options.get("shift", {})
    return None if sh.get("profile", "none") == "none" else float(sh["onset"])


# --------------------------------------------------------------------------- runners
def _reset(policy: Any) -> None:
    r = getattr(policy, "reset", None)
    if callable(r):
        r()


def run_episode(
    policy: Callable[[np.ndarray], Any],
    episode: dict[str, Any],
    env_kwargs: dict[str, Any] | None = None,
    record: bool = False,
    steps: int | None = None,
) -> EpisodeResult:
    """Runs one suite episode single-threaded through [`HSVCentroidEnv`][hsv_env.envs.HSVCentroidEnv]
    (``steps`` default: the task's episode length; the attitude task's metrics with
    ``task="attitude"``)."""
    check_episodes([episode], "run_episode")
    attitude = is_attitude(env_kwargs)
    steps = episode_steps(env_kwargs) if steps is None else steps
    error_key = "angle_error" if attitude else "rate_error"
    metrics = attitude_episode_metrics if attitude else episode_metrics
    env = HSVCentroidEnv(max_episode_steps=steps, **(env_kwargs or {}))
    obs, info = env.reset(options=episode["options"])
    if hasattr(policy, "for_env"):  # built with the env it flies (the oracle)
        policy = policy.for_env(env)
    _reset(policy)
    action0 = obs[PREVIOUS_ACTION].astype(np.float64)
    errs, acts, ts = [], [], []
    hist: dict[str, list] = {
        k: [] for k in ("t", "rate", "rate_ref", "deflection", "shift", "action")
    }
    reason = None
    if record:
        for k in ("t", "rate", "rate_ref", "deflection", "shift"):
            hist[k].append(info[k])
        hist["action"].append(action0)
    for _ in range(steps):
        a = np.clip(np.asarray(policy(obs), dtype=np.float64).reshape(3), -1, 1)
        obs, _, term, trunc, info = env.step(a)
        errs.append(info[error_key])
        acts.append(a)
        ts.append(info["t"])
        if record:
            for k in ("t", "rate", "rate_ref", "deflection", "shift"):
                hist[k].append(info[k])
            hist["action"].append(a)
        if term:
            reason = info["termination_reason"]
            break
        if trunc:
            break
    m = metrics(np.array(errs), np.array(acts), action0, np.array(ts), _onset(episode["options"]))
    traj = {k: np.asarray(v) for k, v in hist.items()} if record else None
    return EpisodeResult(
        episode["id"], episode["severity"], reason is None and len(errs) == steps, len(errs),
        reason, m, traj, **fault_fields(episode["options"]),
    )  # fmt: skip


def _batched_policy(policy: Any, n: int) -> Any:
    if hasattr(policy, "batched"):
        return policy.batched(n)
    if getattr(policy, "stateless", False):
        return policy
    copies = [copy.deepcopy(policy) for _ in range(n)]

    class _Rows:
        def reset(self) -> None:
            for c in copies:
                _reset(c)

        def __call__(self, obs: np.ndarray) -> np.ndarray:
            return np.stack(
                [
                    np.asarray(c(o), dtype=np.float64).reshape(3)
                    for c, o in zip(copies, obs, strict=True)
                ]
            )

    return _Rows()


def run_batched(
    policy: Any,
    episodes: Sequence[dict[str, Any]],
    env_kwargs: dict[str, Any] | None = None,
    num_envs: int = 256,
    steps: int | None = None,
) -> list[EpisodeResult]:
    """Runs the episodes on the Rust batch, ``num_envs`` at a time, in lockstep (``steps``
    default: the task's episode length)."""
    check_episodes(episodes, "run_batched")
    cfg = dict(env_kwargs or {})
    attitude = is_attitude(cfg)
    steps = episode_steps(cfg) if steps is None else steps
    metrics = attitude_episode_metrics if attitude else episode_metrics
    results: list[EpisodeResult] = []
    for start in range(0, len(episodes), num_envs):
        chunk = list(episodes[start : start + num_envs])
        n = len(chunk)
        batch = _core.EnvBatch(cfg, n, 0, steps)
        obs = batch.reset_each([ep["options"] for ep in chunk])
        # a policy built with the env it flies (the oracle) is bound to this batch
        pol = _batched_policy(policy.for_env(batch) if hasattr(policy, "for_env") else policy, n)
        _reset(pol)
        action0 = obs[:, PREVIOUS_ACTION].astype(np.float64)
        errs = np.zeros((steps, n, 3))
        acts = np.zeros((steps, n, 3))
        ts = np.arange(1, steps + 1) * DT
        flown = np.full(n, steps)
        reasons: list[str | None] = [None] * n
        alive = np.ones(n, dtype=bool)
        for k in range(steps):
            a = np.clip(np.asarray(pol(obs), dtype=np.float64).reshape(n, 3), -1, 1)
            (
                obs,
                _,
                term,
                trunc,
            ) = batch.step(np.ascontiguousarray(a))
            errs[k] = batch.angle_errors() if attitude else batch.rate_errors()
            acts[k] = a
            newly = alive & term
            if newly.any():
                codes = batch.termination_codes()
                for j in np.flatnonzero(newly):
                    flown[j] = k + 1
                    reasons[j] = TERMINATION_REASONS[int(codes[j])]
            alive &= ~(term | trunc)
            if not alive.any():
                break
        for i, ep in enumerate(chunk):
            f = flown[i]
            m = metrics(errs[:f, i], acts[:f, i], action0[i], ts[:f], _onset(ep["options"]))
            results.append(
                EpisodeResult(
                    ep["id"],
                    ep["severity"],
                    reasons[i] is None,
                    int(f),
                    reasons[i],
                    m,
                    **fault_fields(ep["options"]),
                )  # fmt: skip
            )
    return results


def run_suite(
    policy: Any,
    suite: str | Path | dict = "public",
    batched: bool = True,
    env_kwargs: dict[str, Any] | None = None,
    num_envs: int = 256,
) -> list[EpisodeResult]:
    """Every episode of a suite, on the vector batch (default) or one by one (an attitude suite,
    ``env_id`` ``ATTITUDE_ENV_ID``, on the attitude task)."""
    s = load_suite(suite)
    if s.get("env_id") == ATTITUDE_ENV_ID:
        env_kwargs = {"task": "attitude", **(env_kwargs or {})}
    if batched:
        return run_batched(policy, s["episodes"], env_kwargs, num_envs)
    return [run_episode(policy, ep, env_kwargs) for ep in s["episodes"]]
