"""The training configuration of ``python -m hsv_env.train``: a typed, checked value.

A configuration is a YAML file (``train/configs/``; ``train/README.md`` lists them all). A file
may start from another with ``extends: <path>`` (relative to the file) and give only the keys
that differ: mappings merge key by key, any other value replaces the base's, and ``null`` removes
a key of the base. [`load_config`][hsv_env.train.config.load_config] resolves the chain and [`TrainConfig.from_dict`][hsv_env.train.config.TrainConfig.from_dict]
checks every key: an unknown key, a wrong type or a value out of range is a ``ValueError`` that
names the key (its dotted path) and the file.

``env_id`` names the training env (``HSVCentroid-v0``, the default, or ``HSVCentroidFaults-v0``,
whose registered keywords ``env`` overrides key by key: [`TrainConfig.env_kwargs`][hsv_env.train.config.TrainConfig.env_kwargs]). The
sections passed through to other checkers keep their own checks: ``env`` (the env's
keywords, checked by the env), ``ppo``/``sac`` (Stable-Baselines3's keyword arguments, checked by
SB3; ``ppo.learning_rate_schedule: linear`` anneals the rate to zero), ``features``, ``residual``
and ``penalty`` (the policy pipeline's, [`hsv_env.policies.pipeline`][hsv_env.policies.pipeline]), ``action`` (the
angular-acceleration action space, [`hsv_env.inversion.action_config`][hsv_env.inversion.action_config]) and ``vec_normalize``
(SB3's ``VecNormalize`` keywords). ``env.conditions`` may be a custom condition set (a dict,
docs/env.md "Custom training distributions"), and ``curriculum`` a list of stages
``{timestep, conditions}`` that switch the training distribution on the Rust batch
(``HSVVecEnv.set_conditions``) once the run has taken that many environment steps.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import _core
from ..files import read_text
from ..inversion import action_config

#: The learning algorithms a configuration may name: ``dagger`` distils the oracle into a PPO
#: network ([`hsv_env.train.distill`][hsv_env.train.distill]; its ``distill`` section).
ALGORITHMS = ("ppo", "sac", "dagger")
#: The activations of ``policy.activation``.
ACTIVATIONS = ("tanh", "relu")
#: The env ids a configuration may train on (``env_id``): the task, and the task with the
#: actuator faults and transport delay (its keywords under those of ``env``).
ENV_IDS = ("HSVCentroid-v0", "HSVCentroidFaults-v0")


def _int(where: str, value: Any, lo: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise ValueError(f"{where}: expected an integer >= {lo}, got {value!r}")
    return int(value)


def _float(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    return float(value)


def _mapping(where: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise ValueError(f"{where}: expected a mapping, got {value!r}")
    return copy.deepcopy(dict(value))


def _section(where: str, data: Any, cls: type, required: tuple[str, ...] = ()) -> dict[str, Any]:
    """A copy of the mapping ``data`` of the dataclass ``cls``: only its keys, the ``required``
    ones present."""
    d = _mapping(where, data)
    _known(where, d, cls)
    for key in required:
        if key not in d:
            raise ValueError(f"{where}.{key}: required")
    return d


def _known(where: str, data: Mapping[str, Any], cls: type) -> None:
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(data) - set(names), key=repr)  # keys of any type (YAML ``1:``)
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(names)})")


#: Keywords of SB3's constructors that the trainer sets itself (never from a configuration).
TRAINER_KEYS = ("policy", "env", "venv", "seed", "device", "policy_kwargs", "tensorboard_log",
                "verbose", "_init_setup_model", "training")  # fmt: skip
#: Keywords of the ``ppo`` section that are the trainer's, not SB3's.
PPO_EXTRA = {"learning_rate_schedule": ("constant", "linear")}
#: Ranges of SB3's keywords that decide memory or that SB3 does not check (inclusive).
SB3_RANGES: dict[str, tuple[float, float]] = {
    "n_steps": (1, 2**16), "batch_size": (2, 2**16), "n_epochs": (1, 1000),
    "buffer_size": (1, 2_000_000), "learning_starts": (0, 10**9), "train_freq": (1, 10**6),
    "gradient_steps": (-1, 10**4), "target_update_interval": (1, 10**6),
    "stats_window_size": (1, 10**6), "sde_sample_freq": (-1, 10**6),
    "learning_rate": (0.0, 1.0), "gamma": (0.0, 1.0), "gae_lambda": (0.0, 1.0), "tau": (0.0, 1.0),
    "clip_range": (0.0, 10.0), "clip_range_vf": (0.0, 10.0), "vf_coef": (0.0, 1e3),
    "max_grad_norm": (0.0, 1e6), "target_kl": (0.0, 1e3), "clip_obs": (0.0, 1e6),
    "clip_reward": (0.0, 1e6), "epsilon": (0.0, 1.0),
}  # fmt: skip
#: Keywords whose SB3 default is None that a configuration may set to a number.
NUMBER_OR_NONE = ("clip_range_vf", "target_kl")
#: Most transitions of one PPO rollout (n_steps x num_envs) and most layers and units of
#: ``policy.net_arch``: what a configuration may ask to allocate.
MAX_ROLLOUT = 2**20
MAX_LAYERS, MAX_WIDTH = 16, 4096


def _sb3_signature(name: str) -> dict[str, Any] | None:
    """The keyword defaults of SB3's ``PPO``, ``SAC`` or ``VecNormalize`` (None without SB3)."""
    import inspect

    try:
        import stable_baselines3
        from stable_baselines3.common.vec_env import VecNormalize

        cls: Any = (
            VecNormalize if name == "vec_normalize" else getattr(stable_baselines3, name.upper())
        )
    except ImportError:
        return None
    return {k: p.default for k, p in inspect.signature(cls.__init__).parameters.items()
            if k != "self" and p.kind is p.POSITIONAL_OR_KEYWORD}  # fmt: skip


def _number(where: str, v: Any, lo: float, hi: float, integer: bool) -> None:
    if isinstance(v, bool) or not isinstance(v, int | float if not integer else int):
        raise ValueError(
            f"{where}: expected {'an integer' if integer else 'a number'}, got {v!r:.60}"
        )
    try:
        ok = lo <= float(v) <= hi
    except OverflowError:
        ok = False
    if not ok:
        raise ValueError(f"{where}: must be in [{lo:g}, {hi:g}], got {v!r:.60}")


def sb3_section(where: str, name: str, data: Any) -> dict[str, Any]:
    """The ``ppo``, ``sac`` or ``vec_normalize`` section checked against the keywords of SB3's
    constructor (read with `inspect.signature`): string keys it takes, not those the trainer
    sets (`TRAINER_KEYS`), each of its default's type (a number where SB3's default is a
    number, a boolean for a boolean, ...), inside `SB3_RANGES`; the ``ppo`` section's
    ``learning_rate_schedule`` (``linear`` needs ``learning_rate``)."""
    d = _mapping(where, data or {})
    sig = _sb3_signature(name)
    extra = PPO_EXTRA if name == "ppo" else {}
    for key in sorted(d, key=repr):
        v, at = d[key], f"{where}.{key}"
        if not isinstance(key, str):
            raise ValueError(f"{where}: unknown key {key!r}")
        if key in TRAINER_KEYS:
            raise ValueError(f"{at}: set by the trainer, not by the configuration")
        if key in extra:
            if v not in extra[key]:
                raise ValueError(f"{at}: {v!r:.60} is not one of {', '.join(extra[key])}")
            continue
        if sig is None:
            continue  # no SB3: training cannot start anyway; the types are checked when it can
        if key not in sig:
            raise ValueError(
                f"{at}: unknown key (known: {', '.join(k for k in sig if k not in TRAINER_KEYS)})"
            )
        default = sig[key]
        lo, hi = SB3_RANGES.get(key, (-1e12, 1e12))
        if isinstance(default, bool):
            if not isinstance(v, bool):
                raise ValueError(f"{at}: expected true or false, got {v!r:.60}")
        elif isinstance(default, int) and key not in ("learning_rate",):
            _number(at, v, lo, hi, integer=True)
        elif isinstance(default, float):
            _number(at, v, lo, hi, integer=False)
        elif isinstance(
            default, str
        ):  # SAC's ent_coef and target_entropy: "auto", "auto_0.1" or a number
            if not isinstance(v, str):
                _number(at, v, 0.0, 1e6, integer=False)
        elif default is None and key in NUMBER_OR_NONE:
            if v is not None:
                _number(at, v, lo, hi, integer=False)
        elif v is not None:
            raise ValueError(f"{at}: not settable from a configuration (SB3 takes an object)")
    if d.get("learning_rate_schedule") == "linear" and "learning_rate" not in d:
        raise ValueError(f"{where}.learning_rate_schedule: linear needs {where}.learning_rate")
    return d


@dataclass(frozen=True)
class EvalConfig:
    """Periodic validation on episodes drawn from the training distribution (seeds 900000+)."""

    #: Environment steps between validations (0: only at the start and the end).
    freq_steps: int = 0
    #: Validation episodes per severity.
    per_severity: int = 4

    @classmethod
    def from_dict(cls, data: Any, where: str = "eval") -> EvalConfig:
        d = _mapping(where, data)
        _known(where, d, cls)
        return cls(
            freq_steps=_int(f"{where}.freq_steps", d.get("freq_steps", 0)),
            per_severity=_int(f"{where}.per_severity", d.get("per_severity", 4), lo=1),
        )


@dataclass(frozen=True)
class NetworkConfig:
    """The policy network (``policy`` section)."""

    net_arch: tuple[int, ...] = (64, 64)
    activation: str = "tanh"
    #: Initial log standard deviation of the Gaussian policy (None: SB3's default).
    log_std_init: float | None = None
    #: Start the action head at zero (a residual policy then starts as its base controller).
    zero_init_head: bool = False

    @classmethod
    def from_dict(cls, data: Any, where: str = "policy") -> NetworkConfig:
        d = _mapping(where, data)
        _known(where, d, cls)
        arch = d.get("net_arch", [64, 64])
        if not isinstance(arch, list | tuple) or not 1 <= len(arch) <= MAX_LAYERS:
            raise ValueError(
                f"{where}.net_arch: expected a list of 1 to {MAX_LAYERS} layer sizes, got {arch!r:.80}"
            )
        for n in arch:
            _number(f"{where}.net_arch", n, 1, MAX_WIDTH, integer=True)
        act = d.get("activation", "tanh")
        if act not in ACTIVATIONS:
            raise ValueError(f"{where}.activation: {act!r} is not one of {', '.join(ACTIVATIONS)}")
        zero = d.get("zero_init_head", False)
        if not isinstance(zero, bool):
            raise ValueError(f"{where}.zero_init_head: expected true or false, got {zero!r}")
        log_std = d.get("log_std_init")
        return cls(
            net_arch=tuple(_int(f"{where}.net_arch", n, lo=1) for n in arch),
            activation=act,
            log_std_init=None if log_std is None else _float(f"{where}.log_std_init", log_std),
            zero_init_head=zero,
        )


@dataclass(frozen=True)
class DistillConfig:
    """Distillation of the oracle by DAgger (``distill`` section; ``algorithm: dagger``).

    ``total_timesteps`` environment steps are split evenly over ``iterations``; in iteration
    i the teacher's action is applied with probability ``beta_decay``^i per step (i = 0 is
    behaviour cloning), the student's otherwise, and the teacher labels every visited state."""

    #: Planner settings of the teacher (``_core.PLANNER_KEYS``; empty: the oracle's defaults).
    teacher: dict[str, Any] = field(default_factory=dict)
    #: DAgger iterations (data collection, then a fit on everything collected so far).
    iterations: int = 6
    #: β_i = beta_decay^i: the probability that the teacher's action is the one applied.
    beta_decay: float = 0.5
    #: Passes over the aggregated data set at each fit.
    epochs: int = 8
    #: Samples per gradient step.
    batch_size: int = 2048
    #: Adam's learning rate of the fits.
    learning_rate: float = 1e-3
    #: PPO environment steps after the distillation, from the distilled weights (0: none).
    fine_tune_steps: int = 0

    @classmethod
    def from_dict(cls, data: Any, where: str = "distill") -> DistillConfig:
        d = _mapping(where, data)
        _known(where, d, cls)
        teacher = _mapping(f"{where}.teacher", d.get("teacher") or {})
        if teacher:
            try:
                _core.Planner(teacher)
            except Exception as e:  # the core's one-line message, with the key's path
                raise ValueError(f"{where}.teacher: {e}") from None
        decay = _float(f"{where}.beta_decay", d.get("beta_decay", 0.5))
        if not 0.0 <= decay <= 1.0:
            raise ValueError(f"{where}.beta_decay: must be in [0, 1], got {decay}")
        lr = _float(f"{where}.learning_rate", d.get("learning_rate", 1e-3))
        if not 0.0 < lr <= 1.0:
            raise ValueError(f"{where}.learning_rate: must be in (0, 1], got {lr}")
        _number(f"{where}.iterations", d.get("iterations", 6), 1, 1000, integer=True)
        _number(f"{where}.epochs", d.get("epochs", 8), 1, 1000, integer=True)
        _number(f"{where}.batch_size", d.get("batch_size", 2048), 2, 2**20, integer=True)
        return cls(
            teacher=teacher,
            iterations=_int(f"{where}.iterations", d.get("iterations", 6), lo=1),
            beta_decay=decay,
            epochs=_int(f"{where}.epochs", d.get("epochs", 8), lo=1),
            batch_size=_int(f"{where}.batch_size", d.get("batch_size", 2048), lo=2),
            learning_rate=lr,
            fine_tune_steps=_int(f"{where}.fine_tune_steps", d.get("fine_tune_steps", 0)),
        )


@dataclass(frozen=True)
class OversampleConfig:
    """Start a ``fraction`` of the training episodes at an altitude drawn from ``altitude``."""

    #: (low, high) initial altitude (m); the core checks each draw against its bounds.
    altitude: tuple[float, float]
    #: Share of the training episodes started in that band, in (0, 1].
    fraction: float

    @classmethod
    def from_dict(cls, data: Any, where: str = "oversample") -> OversampleConfig:
        d = _section(where, data, cls, ("altitude", "fraction"))
        alt = d["altitude"]
        if not isinstance(alt, list | tuple) or len(alt) != 2:
            raise ValueError(f"{where}.altitude: expected [lo, hi] (m), got {alt!r}")
        lo, hi = (_float(f"{where}.altitude", x) for x in alt)
        if not lo < hi:
            raise ValueError(f"{where}.altitude: need lo < hi (m), got {[lo, hi]}")
        f = _float(f"{where}.fraction", d["fraction"])
        if not 0.0 < f <= 1.0:
            raise ValueError(f"{where}.fraction: must be in (0, 1], got {f}")
        return cls(altitude=(lo, hi), fraction=f)


def _check_band(where: str, conditions: Any, band: tuple[float, float]) -> None:
    """An oversampled altitude band is checked as a condition set is (the core's ranges, and a
    trim inside the envelope at every corner): the env's set with its altitude range replaced
    by ``band``."""
    if conditions is None or isinstance(conditions, str):
        conditions = {"base": conditions or "realistic"}
    elif not isinstance(conditions, Mapping):
        return  # the env section's own error comes when the env is built
    banded = {**dict(conditions), "altitude": list(band), "altitude_weights": []}
    try:
        _core.Env({"conditions": banded}, 0)
    except ValueError as e:
        raise ValueError(f"{where}: {band} cannot start every episode: {e}") from None


@dataclass(frozen=True)
class CurriculumStage:
    """From ``timestep`` environment steps on, the training episodes are drawn from
    ``conditions`` (a condition-set name or a custom dict, checked by the core; kept in the
    core's full form, so that a configuration reads back to itself)."""

    timestep: int
    conditions: str | dict[str, Any]

    @classmethod
    def from_dict(cls, data: Any, where: str = "curriculum[0]") -> CurriculumStage:
        if isinstance(data, list | tuple) and len(data) == 2:
            data = {"timestep": data[0], "conditions": data[1]}
        d = _section(where, data, cls, ("timestep", "conditions"))
        conditions = d["conditions"]
        if not isinstance(conditions, str | Mapping):
            raise ValueError(
                f"{where}.conditions: expected a condition-set name or a mapping, "
                f"got {conditions!r}"
            )
        try:  # the core's check, once; its full form of the set
            canonical = _core.Env(
                {"conditions": dict(conditions) if isinstance(conditions, Mapping) else conditions},
                0,
            ).conditions()
        except ValueError as e:
            raise ValueError(f"{where}.conditions: {e}") from None
        return cls(timestep=_int(f"{where}.timestep", d["timestep"]), conditions=canonical)


def _action(
    where: str, data: dict[str, Any] | None, residual: dict[str, Any] | None
) -> dict[str, Any] | None:
    try:
        cfg = action_config(data)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None
    if cfg is not None and residual is not None:
        raise ValueError(f"{where}: an angular-acceleration action takes no residual base")
    return cfg


def _curriculum(where: str, data: Any) -> tuple[CurriculumStage, ...]:
    if data is None:
        return ()
    if not isinstance(data, list | tuple):
        raise ValueError(
            f"{where}: expected a list of stages {{timestep, conditions}}, got {data!r}"
        )
    stages = tuple(CurriculumStage.from_dict(s, f"{where}[{i}]") for i, s in enumerate(data))
    steps = [s.timestep for s in stages]
    if steps != sorted(set(steps)):
        raise ValueError(f"{where}: the stages' timesteps must increase strictly, got {steps}")
    return stages


@dataclass(frozen=True)
class TrainConfig:
    """One training run's configuration (every key of a ``train/configs`` file)."""

    #: Environment steps to train.
    total_timesteps: int
    algorithm: str = "ppo"
    seed: int = 0
    #: Sub-environments of the training VecEnv.
    num_envs: int = 16
    torch_threads: int = 1
    #: Observation frames stacked as the policy's input.
    frame_stack: int = 1
    #: Observation features ([`hsv_env.policies.pipeline.feature_config`][hsv_env.policies.pipeline.feature_config]).
    features: dict[str, Any] | None = None
    #: Residual base controller ([`hsv_env.policies.pipeline.residual_config`][hsv_env.policies.pipeline.residual_config]).
    residual: dict[str, Any] | None = None
    #: Penalties on the residual ([`hsv_env.policies.pipeline.PolicyInputVecEnv`][hsv_env.policies.pipeline.PolicyInputVecEnv]).
    penalty: dict[str, Any] | None = None
    #: The policy's action space ([`hsv_env.inversion.action_config`][hsv_env.inversion.action_config]): None, the env's
    #: deflections, or ``{space: nu, nu_max}``, an angular acceleration through the nominal
    #: inversion.
    action: dict[str, Any] | None = None
    #: The training env: ``HSVCentroid-v0`` or ``HSVCentroidFaults-v0`` (whose keywords,
    #: ``_core.FAULTS_ENV_KWARGS``, sit under those of ``env``: [`env_kwargs`][hsv_env.train.config.TrainConfig.env_kwargs]).
    env_id: str = "HSVCentroid-v0"
    #: HSVCentroid-v0 keywords of the training env (``conditions`` among them).
    env: dict[str, Any] = field(default_factory=dict)
    #: SB3 ``VecNormalize`` keywords (None: no normalisation).
    vec_normalize: dict[str, Any] | None = None
    #: SB3 ``PPO`` keywords.
    ppo: dict[str, Any] = field(default_factory=dict)
    #: SB3 ``SAC`` keywords.
    sac: dict[str, Any] = field(default_factory=dict)
    policy: NetworkConfig = field(default_factory=NetworkConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    #: Environment steps between checkpoints (0: none).
    checkpoint_freq_steps: int = 0
    oversample: OversampleConfig | None = None
    #: Stages of the training distribution, by environment step (the Rust batch only).
    curriculum: tuple[CurriculumStage, ...] = ()
    #: The distillation of ``algorithm: dagger`` (None for PPO and SAC).
    distill: DistillConfig | None = None

    @classmethod
    def from_dict(cls, data: Any, where: str = "config") -> TrainConfig:
        """The checked configuration of a resolved mapping (no ``extends`` left)."""
        d = _mapping(where, data)
        _known(where, d, cls)
        if "total_timesteps" not in d:
            raise ValueError(f"{where}: total_timesteps: required")
        algo = str(d.get("algorithm", "ppo")).lower()
        if algo not in ALGORITHMS:
            raise ValueError(f"{where}: algorithm: {algo!r} is not one of {', '.join(ALGORITHMS)}")

        def optional(key: str) -> dict[str, Any] | None:
            v = d.get(key)
            return None if v is None or v == {} else _mapping(f"{where}: {key}", v)

        env_id = d.get("env_id", "HSVCentroid-v0")
        if env_id not in ENV_IDS:
            raise ValueError(f"{where}: env_id: {env_id!r} is not one of {', '.join(ENV_IDS)}")
        over = d.get("oversample")
        curriculum = _curriculum(f"{where}: curriculum", d.get("curriculum"))
        if curriculum and over:
            raise ValueError(
                f"{where}: curriculum: switches the distribution of the Rust batch, which an "
                "oversample section replaces by a DummyVecEnv; use altitude_weights in the "
                "stages' conditions instead of oversample"
            )
        env = _mapping(f"{where}: env", d.get("env") or {})
        ppo = sb3_section(f"{where}: ppo", "ppo", d.get("ppo"))
        num_envs = _int(f"{where}: num_envs", d.get("num_envs", 16), lo=1)
        if algo == "ppo" and ppo.get("n_steps", 2048) * num_envs > MAX_ROLLOUT:
            raise ValueError(
                f"{where}: ppo.n_steps: n_steps x num_envs = {ppo.get('n_steps', 2048) * num_envs} "
                f"transitions per rollout, more than {MAX_ROLLOUT}"
            )
        oversample = OversampleConfig.from_dict(over, f"{where}: oversample") if over else None
        if d.get("distill") is not None and algo != "dagger":
            raise ValueError(f"{where}: distill: only with algorithm: dagger, not {algo}")
        distill = (
            DistillConfig.from_dict(d.get("distill") or {}, f"{where}: distill")
            if algo == "dagger"
            else None
        )
        if distill is not None and (over or curriculum):
            raise ValueError(
                f"{where}: distill: flies the Rust batch without oversample or curriculum"
            )
        if oversample is not None:
            _check_band(f"{where}: oversample.altitude", env.get("conditions"), oversample.altitude)
        return cls(
            total_timesteps=_int(f"{where}: total_timesteps", d["total_timesteps"], lo=1),
            algorithm=algo,
            seed=_int(f"{where}: seed", d.get("seed", 0)),
            num_envs=num_envs,
            torch_threads=_int(f"{where}: torch_threads", d.get("torch_threads", 1), lo=1),
            frame_stack=_int(f"{where}: frame_stack", d.get("frame_stack", 1), lo=1),
            features=optional("features"),
            residual=optional("residual"),
            penalty=optional("penalty"),
            action=_action(f"{where}: action", optional("action"), optional("residual")),
            env_id=env_id,
            env=env,
            vec_normalize=None
            if optional("vec_normalize") is None
            else sb3_section(f"{where}: vec_normalize", "vec_normalize", d["vec_normalize"]),
            ppo=ppo,
            sac=sb3_section(f"{where}: sac", "sac", d.get("sac")),
            policy=NetworkConfig.from_dict(d.get("policy") or {}, f"{where}: policy"),
            eval=EvalConfig.from_dict(d.get("eval") or {}, f"{where}: eval"),
            checkpoint_freq_steps=_int(
                f"{where}: checkpoint_freq_steps", d.get("checkpoint_freq_steps", 0)
            ),
            oversample=oversample,
            curriculum=curriculum,
            distill=distill,
        )

    def env_kwargs(self) -> dict[str, Any]:
        """The full keywords of the training env: those ``env_id`` registers with (the faults
        env's ``_core.FAULTS_ENV_KWARGS``), overridden by ``env``'s; training, validation and
        the saved policy all use these."""
        base: dict[str, Any] = {}
        if self.env_id == "HSVCentroidFaults-v0":
            base = {k: copy.deepcopy(v) for k, v in dict(_core.FAULTS_ENV_KWARGS).items()}
            for k, v in base.items():  # YAML-shaped values (lists for tuples)
                if isinstance(v, tuple):
                    base[k] = list(v)
        return {**base, **copy.deepcopy(self.env)}

    def to_dict(self) -> dict[str, Any]:
        """A plain mapping (lists for tuples) that [`from_dict`][hsv_env.train.config.TrainConfig.from_dict] reads back to ``self``."""

        def plain(v: Any) -> Any:
            if isinstance(v, tuple):
                return [plain(x) for x in v]
            if isinstance(v, dict):
                return {k: plain(x) for k, x in v.items()}
            return v

        out: dict[str, Any] = plain(dataclasses.asdict(self))
        return out

    def replace(self, **changes: Any) -> TrainConfig:
        """A copy with some fields changed (checked again)."""
        return TrainConfig.from_dict({**self.to_dict(), **changes})


def merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """``override`` on top of ``base``: mappings merge key by key, other values replace, and
    ``None`` removes the key."""
    out = copy.deepcopy(dict(base))
    for key, value in override.items():
        if value is None:
            out.pop(key, None)
        elif isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


#: Bounds of a configuration file: its size, the length of its ``extends`` chain and the depth
#: of its nesting (YAML aliases are refused: a few hundred bytes of them expand to billions).
MAX_CONFIG_BYTES = 1024 * 1024
MAX_EXTENDS = 16
MAX_CONFIG_DEPTH = 32


def _safe_yaml(text: str, where: Path) -> Any:
    """``yaml.safe_load`` (plain data only) without aliases, nested at most
    [`MAX_CONFIG_DEPTH`][hsv_env.train.config.MAX_CONFIG_DEPTH] deep; a one-line ``ValueError`` otherwise."""
    import yaml

    class Loader(yaml.SafeLoader):
        depth = 0

        def compose_node(self, parent: Any, index: Any) -> Any:
            if self.check_event(yaml.AliasEvent):
                raise ValueError(f"{where}: YAML aliases (*name) are not accepted")
            self.depth += 1
            if self.depth > MAX_CONFIG_DEPTH:
                raise ValueError(f"{where}: nested deeper than {MAX_CONFIG_DEPTH} levels")
            try:
                return super().compose_node(parent, index)
            finally:
                self.depth -= 1

    try:
        return yaml.load(text, Loader=Loader)  # noqa: S506 - a SafeLoader: plain data only
    except yaml.YAMLError as e:
        raise ValueError(f"{where}: not valid YAML ({' '.join(str(e).split())})") from None
    except RecursionError:
        raise ValueError(f"{where}: nested too deeply") from None


def resolve(path: str | Path, _chain: tuple[Path, ...] = ()) -> dict[str, Any]:
    """The mapping of a configuration file with its ``extends`` chain applied (a regular file
    of at most `MAX_CONFIG_BYTES`, a chain of at most `MAX_EXTENDS` files)."""
    given, path = Path(path), Path(path).resolve()
    if path in _chain:
        raise ValueError(
            f"{path}: extends: a cycle ({' -> '.join(p.name for p in (*_chain, path))})"
        )
    if len(_chain) >= MAX_EXTENDS:
        raise ValueError(f"{_chain[0]}: extends: a chain of more than {MAX_EXTENDS} files")
    data = _safe_yaml(read_text(given, "config", MAX_CONFIG_BYTES), path) or {}
    if not isinstance(data, Mapping):
        raise ValueError(f"{path}: expected a mapping of configuration keys")
    data = dict(data)
    parent = data.pop("extends", None)
    if parent is None:
        return data
    if not isinstance(parent, str):
        raise ValueError(f"{path}: extends: expected a file path, got {parent!r}")
    base_path = (path.parent / parent).resolve()
    if not base_path.exists():
        raise ValueError(f"{path}: extends: no configuration at {base_path}")
    return merge(resolve(base_path, (*_chain, path)), data)


def load_config(path: str | Path) -> TrainConfig:
    """The checked configuration of a file (its ``extends`` chain resolved)."""
    return TrainConfig.from_dict(resolve(path), where=str(path))
