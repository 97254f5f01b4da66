"""Metrics of docs/benchmark.md §4 and suite runs for any policy.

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
([`hsv_env.statistics`][hsv_env.statistics], docs/benchmark.md §4); failed episodes keep their metrics over the
steps flown.
"""

from __future__ import annotations

import copy
import csv
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .controllers import TrimHold as TrimHold  # re-exported: the zero-input reference
from .envs import HSVCentroidEnv
from .errors import InvalidInputError
from .files import read_text
from .observation import PREVIOUS_ACTION
from .options import SEVERITIES, flatten_reset_options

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
    from .tuning import check_suite_name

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
    from .tuning import check_episodes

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
    from .tuning import check_episodes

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
    from .tuning import check_episodes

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
        obs = batch.reset_each([flatten_reset_options(ep["options"]) for ep in chunk])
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


# --------------------------------------------------------------------------- tables
def summarize(results: Sequence[EpisodeResult], controller: str = "policy") -> list[dict[str, Any]]:
    """One row per severity: the success rate and, for every metric ``m``, ``m_mean``,
    ``m_mean_ci_low``/``_high``, ``m_iqm``, ``m_iqm_ci_low``/``_high`` and ``m_p95``
    ([`hsv_env.statistics.group_table`][hsv_env.statistics.group_table]; results with a ``run`` attribute from several
    training seeds get the intervals of [`hsv_env.statistics.runs_episodes_ci`][hsv_env.statistics.runs_episodes_ci])."""
    from .statistics import group_table

    rs = list(results)
    attitude = bool(rs) and "angle_rms_after_onset" in rs[0].metrics
    metrics = ATTITUDE_METRICS if attitude else METRICS
    return group_table(rs, metrics, SEVERITIES, controller=controller)


def _ci(r: dict[str, Any], m: str, stat: str) -> str:
    from .statistics import fmt_ci

    return fmt_ci(r[f"{m}_{stat}"], (r[f"{m}_{stat}_ci_low"], r[f"{m}_{stat}_ci_high"]), 3)


#: Columns of the per-entry suite table of [`summarize`][hsv_env.evaluation.summarize] rows (rates °/s, variation °/step).
SUMMARY_COLUMNS = (
    ("controller", lambda r: str(r["controller"])),
    ("success %", lambda r: f"{100 * r['success_rate']:.0f}"),
    ("RMS after onset: mean [95 % CI]", lambda r: _ci(r, "rms_after_onset", "mean")),
    ("IQM [95 % CI]", lambda r: _ci(r, "rms_after_onset", "iqm")),
    ("p95", lambda r: f"{r['rms_after_onset_p95']:.3f}"),
    ("RMS mean (p / q / r)", lambda r: f"{r['rms_mean']:.3f} ({r['rms_p_mean']:.3f} / {r['rms_q_mean']:.3f} / "
                                       f"{r['rms_r_mean']:.3f})"),
    ("peak q after onset mean / p95",
     lambda r: f"{r['peak_error_after_onset_q_mean']:.3f} / {r['peak_error_after_onset_q_p95']:.3f}"),
    ("control variation [°/step]", lambda r: f"{r['control_variation_mean']:.3f}"),
    ("saturation", lambda r: f"{r['saturation_mean']:.3f}"),
)  # fmt: skip


#: Columns of the attitude task's per-entry table (angles in degrees, docs/attitude.md).
ATTITUDE_SUMMARY_COLUMNS = (
    ("controller", lambda r: str(r["controller"])),
    ("success %", lambda r: f"{100 * r['success_rate']:.0f}"),
    ("angle RMS after onset [°]: mean [95 % CI]", lambda r: _ci(r, "angle_rms_after_onset", "mean")),
    ("IQM [95 % CI]", lambda r: _ci(r, "angle_rms_after_onset", "iqm")),
    ("p95", lambda r: f"{r['angle_rms_after_onset_p95']:.3f}"),
    ("α / β / μ RMS after onset [°]",
     lambda r: f"{r['angle_rms_after_onset_alpha_mean']:.3f} / {r['angle_rms_after_onset_beta_mean']:.3f} / "
               f"{r['angle_rms_after_onset_mu_mean']:.3f}"),
    ("effort", lambda r: f"{r['effort_mean']:.4f}"),
    ("control variation [°/step]", lambda r: f"{r['control_variation_mean']:.3f}"),
    ("saturation", lambda r: f"{r['saturation_mean']:.3f}"),
)  # fmt: skip


def to_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """A markdown table per severity ([`hsv_env.statistics.markdown`][hsv_env.statistics.markdown], the one formatter,
    with `SUMMARY_COLUMNS`): success, ``rms_after_onset`` (mean and IQM with 95 %
    bootstrap intervals, p95), the whole-episode RMS and its per-axis means, the peak q error
    after the onset, control variation, saturation."""
    from .statistics import markdown

    attitude = bool(rows) and "angle_rms_after_onset_mean" in rows[0]
    columns = ATTITUDE_SUMMARY_COLUMNS if attitude else SUMMARY_COLUMNS
    return "\n" + markdown(rows, columns, "severity", SEVERITIES)


# --------------------------------------------------------------------------- scoring trained models
#: Seeds of ``--unseen`` episodes: ``UNSEEN_SEED_BASE + 1000·severity_index + k``, disjoint from
#: every shipped suite and from training validation.
UNSEEN_SEED_BASE = 700_000
#: training env arguments a model is evaluated under by default: those that change what the
#: policy observes or how the vehicle is simulated (``task``: the rate or the attitude task),
#: and that a suite's episode options cannot express. Everything else (severity and reward weights, model-error ranges, the retired
#: ``randomize_initial``, ``obs_noise`` used as training-time noise augmentation) shaped the
#: training distribution only; the suite's options fix every drawn quantity.
STRUCTURAL_KEYS = ("observe_shift", "substeps", "kappa", "task")


def evaluation_env_kwargs(train_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The env arguments to evaluate a model under: the structural part of its training ones."""
    return {k: v for k, v in (train_kwargs or {}).items() if k in STRUCTURAL_KEYS}


def distribution_env_kwargs(train_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The env arguments that draw episodes like training did (for ``--unseen``), less the
    severity mix (each severity is drawn separately) and retired arguments."""
    drop = ("severity", "severity_weights", "reward_weights", "randomize_initial")
    return {k: v for k, v in (train_kwargs or {}).items() if k not in drop}


def draw_suite(
    env_kwargs: dict[str, Any] | None, per_severity: int, seed_base: int, name: str = "drawn"
) -> dict[str, Any]:
    """A suite of ``per_severity`` episodes per severity drawn from the env with these arguments
    (the severities of positive weight in ``severity_weights``, when it is given); episode k of
    severity j uses seed ``seed_base + 1000·j + k`` (fully resolved options stored)."""
    from .suites import check_per_group

    check_per_group(per_severity)
    kw = distribution_env_kwargs(env_kwargs)
    weights = (env_kwargs or {}).get("severity_weights") or {}
    episodes = []
    for j, sev in enumerate(SEVERITIES):
        if weights and not weights.get(sev, 0.0) > 0.0:
            continue  # a severity the distribution never draws (the faults env: no nominal)
        env = HSVCentroidEnv(severity=sev, **kw)
        for k in range(int(per_severity)):
            seed = int(seed_base) + 1000 * j + k
            _, info = env.reset(seed=seed)
            episodes.append(
                {"id": f"{sev}-{k:03d}", "severity": sev, "seed": seed, "options": info["scenario"]}
            )
    return {"name": name, "version": 1, "env_id": "HSVCentroid-v0", "episode_steps": _core.MAX_EPISODE_STEPS,
            "generator": f"hsv_env.evaluation.draw_suite(seed_base={seed_base})", "episodes": episodes}  # fmt: skip


def _describe(matrix: np.ndarray) -> dict[str, Any]:
    """mean/IQM/p95 and 95 % intervals (over episodes, every run kept, when there are several runs)."""
    from . import statistics

    return statistics.describe(matrix if matrix.shape[0] > 1 else matrix[0])


def pooled_rows(runs: Sequence[Sequence[EpisodeResult]], label: str) -> list[dict[str, Any]]:
    """One row per severity over runs × episodes: success, and every metric's statistics."""
    rows = []
    metrics = list(runs[0][0].metrics)
    for sev in SEVERITIES:
        per_run = [[r for r in rs if r.severity == sev] for rs in runs]
        if not per_run[0]:
            continue
        ids = [r.id for r in per_run[0]]
        if any([r.id for r in rs] != ids for rs in per_run):
            raise ValueError("runs were evaluated on different episodes")
        succ = np.array([[float(r.success) for r in rs] for rs in per_run])
        row: dict[str, Any] = {"controller": label, "severity": sev, "runs": len(runs),
                               "episodes": len(ids)}  # fmt: skip
        d = _describe(succ)
        row["success_rate"] = d["mean"]
        row["success_rate_ci"] = list(d["mean_ci"])
        for m in metrics:
            mat = np.array([[r.metrics[m] for r in rs] for rs in per_run], dtype=np.float64)
            nan = np.isnan(mat)
            if nan.all():  # undefined for every episode (rms_after_onset without an onset)
                d = {"mean": float("nan"), "iqm": float("nan"), "p95": float("nan"),
                     "mean_ci": (float("nan"),) * 2, "iqm_ci": (float("nan"),) * 2}  # fmt: skip
            elif nan.any():  # defined for some episodes: one pooled sample of those
                d = _describe(mat[~nan][None, :])
            else:
                d = _describe(mat)
            row[f"{m}_mean"] = d["mean"]
            row[f"{m}_mean_ci"] = list(d["mean_ci"])
            row[f"{m}_iqm"] = d["iqm"]
            row[f"{m}_iqm_ci"] = list(d["iqm_ci"])
            row[f"{m}_p95"] = d["p95"]
        rows.append(row)
    return rows


def _pooled_ci(r: dict[str, Any], key: str, stat: str) -> str:
    from .statistics import fmt_ci

    return fmt_ci(r[f"{key}_{stat}"], r[f"{key}_{stat}_ci"], 4)


def pooled_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """A markdown table of [`pooled_rows`][hsv_env.evaluation.pooled_rows] (the one formatter,
    [`hsv_env.statistics.markdown`][hsv_env.statistics.markdown]): success, the RMS after the onset (mean and IQM with 95 %
    intervals, p95) and the control variation."""
    from .statistics import markdown

    key = "rms_after_onset" if rows and "rms_after_onset_mean" in rows[0] else "rms"
    columns = (
        ("controller", lambda r: str(r["controller"])),
        ("severity", lambda r: str(r["severity"])),
        ("runs × episodes", lambda r: f"{r['runs']} × {r['episodes']}"),
        ("success %", lambda r: f"{100 * r['success_rate']:.0f}"),
        (f"{key} mean [95 % CI] (°/s)", lambda r: _pooled_ci(r, key, "mean")),
        ("IQM [95 % CI]", lambda r: _pooled_ci(r, key, "iqm")),
        ("p95", lambda r: f"{r[f'{key}_p95']:.4f}"),
        ("control variation (°/step)", lambda r: f"{r['control_variation_mean']:.3f}"),
    )  # fmt: skip
    return markdown(rows, columns, group_key=None)


def evaluate_policies(
    targets: Sequence[str | Path],
    suite: str | Path | dict = "public",
    env_kwargs: dict[str, Any] | None = None,
    episodes: int | None = None,
    unseen: int | None = None,
    label: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> tuple[list[dict[str, Any]], list[list[EpisodeResult]]]:
    """Scores each target on the same episodes; returns pooled rows and per-target results.
    Inference runs on one torch thread meanwhile (restored after); ``progress`` receives a line
    before and after each target (``"[1/3] runs/a: 1000 episodes ..."``)."""
    import time

    from .policies import load

    if not targets:
        raise ValueError("targets: give at least one run directory, model zip or policy name")
    policies = [load(t) for t in targets]
    kw = evaluation_env_kwargs(policies[0].env_kwargs) if env_kwargs is None else dict(env_kwargs)
    if unseen is not None:
        from .suites import check_per_group

        check_per_group(unseen, "unseen")
        s = draw_suite(policies[0].env_kwargs if env_kwargs is None else env_kwargs, unseen,
                       UNSEEN_SEED_BASE, name="unseen")  # fmt: skip
    else:
        s = load_suite(suite)
    if episodes is not None:
        if episodes < 1:
            raise ValueError(f"episodes: must be >= 1, got {episodes}")
        s = select(s, per_severity=episodes)
    say = progress or (lambda line: None)
    results = []
    with _one_torch_thread():
        for i, (t, p) in enumerate(zip(targets, policies, strict=True), start=1):
            say(
                f"[{i}/{len(targets)}] {t}: {len(s['episodes'])} episodes of {s.get('name', 'suite')} ..."
            )
            t0 = time.perf_counter()
            results.append(run_suite(p, s, batched=True, env_kwargs=kw))
            ok = sum(r.success for r in results[-1])
            say(f"[{i}/{len(targets)}] {t}: done in {time.perf_counter() - t0:.1f} s, "
                f"{ok} of {len(results[-1])} flown")  # fmt: skip
    name = label or (Path(str(targets[0])).name if len(targets) == 1 else "pooled")
    return pooled_rows(results, name), results


# --------------------------------------------------------------------------- tracking CSV
#: Columns of a recorded episode's tracking CSV (``python -m hsv_env.scenario --csv``,
#: ``python -m hsv_env.compare``'s CSV), SI units.
TRACKING_COLUMNS: tuple[str, ...] = (
    "controller", "t", "p", "q", "r", "p_ref", "q_ref", "r_ref", "da", "de", "dr",
    "e_p", "e_q", "e_r", "dx", "dy", "dz",
)  # fmt: skip


def tracking_rows(histories: Mapping[str, Any]) -> list[list[Any]]:
    """Rows of `TRACKING_COLUMNS` for recorded episode results (SI units)."""
    rows: list[list[Any]] = []
    for name, res in histories.items():
        tr = res.trajectory
        cmd = tr["action"] * np.radians(20.0)
        err = tr["rate"] - tr["rate_ref"]
        for k in range(len(tr["t"])):
            rows.append([
                name, float(tr["t"][k]), *tr["rate"][k].tolist(), *tr["rate_ref"][k].tolist(),
                *cmd[k].tolist(), *err[k].tolist(), *tr["shift"][k].tolist(),
            ])  # fmt: skip
    return rows


def write_tracking_csv(histories: Mapping[str, Any], path: str | Path) -> None:
    """Writes [`tracking_rows`][hsv_env.evaluation.tracking_rows] with a header of `TRACKING_COLUMNS`."""
    with Path(path).open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(TRACKING_COLUMNS)
        w.writerows(tracking_rows(histories))


# --------------------------------------------------------------------------- one call to compare
#: The groups of a paired comparison per suite kind: by shift severity, or, on a suite grouped by
#: fault (``faults``), by fault kind, by faulty surface and by transport delay (the bench's tables).
PAIRED_GROUPINGS: dict[str, tuple[str, ...]] = {
    "severity": ("severity",),
    "fault": ("fault", "surface", "delay"),
}

#: The delays of the faults tables' per-delay groups (docs/benchmark.md §3.2: 0…4 control steps).
FAULT_DELAYS: tuple[int, ...] = (0, 1, 2, 3, 4)


def paired_groups(
    results: Mapping[str, Sequence[EpisodeResult]],
    reference: str,
    floor: str | None = None,
    by: str = "severity",
) -> list[tuple[str, str, list[Any], dict[Any, str] | None, list[dict[str, Any]]]]:
    """The bench's paired tables of ``results`` (entry name → its results on the same episodes)
    against ``reference``, with the excess over ``floor``: ``by="severity"``, one table per shift
    severity ([`hsv_env.statistics.paired_table`][hsv_env.statistics.paired_table]); ``by="fault"`` (the ``faults`` suite,
    docs/benchmark.md §3.2), per fault kind, per faulty surface (episodes with a fault) and per
    transport delay, paired over the episodes both entries fly, per axis too. Returns, per
    table, ``(group key, title, groups, group labels, rows)``; every row names its group key in
    ``"by"``."""
    from . import statistics as st

    if reference not in results:
        raise InvalidInputError(
            f"reference: {reference!r} is not an entry (entries: {', '.join(results)})"
        )
    if by not in PAIRED_GROUPINGS:
        raise InvalidInputError(f"by: {by!r} is not one of {', '.join(PAIRED_GROUPINGS)}")
    out: list[tuple[str, str, list[Any], dict[Any, str] | None, list[dict[str, Any]]]] = []
    if by == "severity":
        rows = st.paired_table(results, reference, floor, "rms_after_onset", SEVERITIES)
        for r in rows:
            r["by"] = "severity"
        return [("severity", "Per shift severity", list(SEVERITIES), None, rows)]
    recs = {
        n: [{"id": r.id, "fault": r.fault_kind, "surface": r.fault_surface, "delay": r.delay,
             "success": r.success, "metrics": r.metrics} for r in rs]
        for n, rs in results.items()
    }  # fmt: skip
    ref = results[reference]
    kinds = [k for k in _core.FAULT_KINDS if any(r.fault_kind == k for r in ref)]
    delays = sorted(set(FAULT_DELAYS) | {r.delay for r in ref})
    for key, groups, title, labels in (
        ("fault", kinds, "Per fault kind", None),
        ("surface", list(_core.SURFACES), "Per faulty surface (episodes with a fault)", None),
        ("delay", delays, "Per transport delay (every kind)",
         {d: f"delay {d} ({d * 10} ms)" for d in delays}),
    ):  # fmt: skip
        rows = st.paired_table(recs, reference, floor, "rms_after_onset", groups, group_key=key,
                               flown_pairs=True, axes=st.AFTER_ONSET_AXES)  # fmt: skip
        for r in rows:
            r["by"] = key
        out.append((key, title, list(groups), labels, rows))
    return out


@dataclass
class Comparison:
    """What [`compare`][hsv_env.evaluation.compare] returns: the paired rows (``rows``, each naming its group key in
    ``"by"`` and its entry in ``"entry"``, its display name in ``"label"``), per table
    (``tables``: group key, title, groups, group labels, rows), and every entry's episode
    results (``results``). ``str()`` and [`markdown`][hsv_env.evaluation.Comparison.markdown] give the bench's tables."""

    suite: str
    reference: str
    floor: str | None
    tables: list[tuple[str, str, list[Any], dict[Any, str] | None, list[dict[str, Any]]]]
    results: dict[str, list[EpisodeResult]] = field(repr=False)

    @property
    def rows(self) -> list[dict[str, Any]]:
        return [r for t in self.tables for r in t[4]]

    def table(self, by: str) -> list[dict[str, Any]]:
        """The rows of one grouping (``"severity"``; ``"fault"``, ``"surface"``, ``"delay"``)."""
        for key, _, _, _, rows in self.tables:
            if key == by:
                return rows
        raise InvalidInputError(
            f"by: {by!r} is not a grouping of this comparison ({', '.join(t[0] for t in self.tables)})"
        )

    def row(self, entry: str, group: Any, by: str | None = None) -> dict[str, Any]:
        """The row of ``entry`` (its name or label) in ``group`` (of grouping ``by``, default
        the first)."""
        for r in self.table(by or self.tables[0][0]):
            if entry in (r["entry"], r.get("label")) and r[r["by"]] == group:
                return r
        raise InvalidInputError(f"row: no row of {entry!r} in group {group!r}")

    def markdown(self) -> str:
        """The paired tables (`hsv_env.statistics.PAIRED_COLUMNS` per severity, or
        `hsv_env.statistics.FLOWN_PAIRED_COLUMNS` per fault kind, surface and delay)."""
        from . import statistics as st

        if [t[0] for t in self.tables] == ["severity"]:
            return st.paired_markdown(self.tables[0][4], SEVERITIES)
        return "\n".join(
            f"**{title}**\n\n" + st.flown_paired_markdown(rows, groups, key, labels)
            for key, title, groups, labels, rows in self.tables
        )

    def __str__(self) -> str:
        return self.markdown()


class _one_torch_thread:
    """A context in which torch (when imported) runs on one thread, restored after: batched
    inference of small networks is several times faster so than on threads that contend with
    the Rust pool stepping the batch."""

    def __enter__(self) -> None:
        import sys

        self._torch = sys.modules.get("torch")
        if self._torch is not None:
            self._threads = self._torch.get_num_threads()
            self._torch.set_num_threads(1)

    def __exit__(self, *exc: object) -> None:
        if self._torch is not None:
            self._torch.set_num_threads(self._threads)


def _policy_label(spec: Any) -> str:
    if isinstance(spec, (str, Path)):
        return str(spec)
    return str(getattr(spec, "__name__", None) or type(spec).__name__)


def compare(
    policy: Any,
    suite: str | Path | dict = "public",
    reference: str = "tsmc",
    *,
    label: str | None = None,
    others: Sequence[Any] = (),
    floor: bool = True,
    episodes: int | None = None,
    preset: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    num_envs: int = 256,
) -> Comparison:
    """Scores ``policy`` on ``suite`` paired against ``reference`` in one call: the bench's
    paired table (success with its Wilson interval, IQM, mean and p95 of ``rms_after_onset``,
    the paired difference to the reference with its interval, P(better), the verdict and the
    paired excess over the oracle floor), per shift severity, or on the ``faults`` suite per
    fault kind, faulty surface and delay.

    ``policy`` and each of ``others`` is anything `hsv_env.entries.resolve` takes: a
    callable ``obs -> action`` (with an optional ``reset()``; ``stateless = True`` to be called
    on the whole batch), an entry name (``"tsmc_smdo"``), ``"module:callable"``, a training run
    directory, a model ``.zip`` or a packaged policy name. ``reference`` is an entry name (TSMC
    by default). ``floor``: list the oracle from its results file when that file holds these
    episodes (``python -m hsv_env.oracle``; never flown here: it is slow), with each entry's
    excess over it. ``episodes``: at most this many episodes per group (severity or fault
    kind). ``preset``: the sliding-mode gains (default: the suite's conditions). Inference in
    torch runs on one thread meanwhile (the bench's setting; restored after).

    >>> from hsv_env import evaluation as ev
    >>> def damp(obs):  # a rate-damping law: deflection against the rate error
    ...     return -2.0 * obs[..., 9:12] * [1.0, -1.0, 1.0]
    >>> cmp = ev.compare(damp, "public", episodes=2)  # doctest: +SKIP
    >>> print(cmp)  # doctest: +SKIP
    """
    from . import entries
    from . import oracle_results as orr

    s = load_suite(suite)
    if episodes is not None:
        if episodes < 1:
            raise InvalidInputError(f"episodes: must be >= 1, got {episodes}")
        s = select(s, per_severity=episodes)
    if reference not in entries.NAMES:
        raise InvalidInputError(
            f"reference: {reference!r} is not one of {', '.join(entries.NAMES)}"
        )
    conditions = s.get("conditions", "realistic")
    preset = preset or ("ideal" if conditions == "ideal" else "realistic")
    specs = [(label or _policy_label(policy), policy)]
    specs += [(_policy_label(o), o) for o in others]
    names = [n for n, _ in specs]
    if reference in names or len(set(names)) != len(names):
        raise InvalidInputError(
            f"label: the entries' names must differ from each other and from the reference "
            f"{reference!r}, got {', '.join(names)} (give label=...)"
        )
    built = {n: entries.resolve(p, preset) for n, p in specs}
    built[reference] = entries.make(reference, preset)
    results: dict[str, list[EpisodeResult]] = {}
    with _one_torch_thread():
        for n, p in built.items():
            results[n] = run_suite(p, s, env_kwargs=env_kwargs, num_envs=num_envs)
    floor_name = None
    if floor and not env_kwargs:
        shipped = orr.load(s)
        if shipped is not None:
            floor_name = entries.ORACLE
            results[floor_name] = shipped
    by = "fault" if s.get("group_key") == "fault" else "severity"
    tables = paired_groups(results, reference, floor_name, by)
    for t in tables:
        for r in t[4]:
            r["label"] = entries.LABELS.get(r["entry"], r["entry"])
    return Comparison(str(s.get("name", suite)), reference, floor_name, tables, results)
