"""The model-based baselines, written in Rust (``src/controllers``): TSMC, TSMC + RBF neural
network, TSMC + sliding-mode disturbance observer, and incremental nonlinear dynamic inversion
(INDI).

Each is a policy with the interface of a trained one: ``reset()`` and ``__call__(obs) -> action``
(normalised [δa, δe, δr]/20° in [-1, 1]), plus ``batched(n)`` for the vector env. They decode the
observation ([`hsv_env.decode_observation`][hsv_env.decode_observation]) and use only it and the nominal affine model
f(x), G(x) of docs/model.md §6.4 computed from the observed state; they never see the true shift or
inertia (a privileged observation's shift entries are ignored). Gains are keyword arguments;
``gains()`` lists them with their values; see the module docs of ``src/controllers/*.rs`` for
the laws and the derivation of the defaults.

``preset`` chooses the tuned gains: ``"realistic"`` (the default, tuned for the realistic
conditions of docs/benchmark.md §2: corridor, model error, sensor noise and bias) or
``"ideal"`` (the version-1 gains for perfect sensors at the paper's point, which reproduce the
ideal suite's results). Keyword gains override the preset's.
"""

from __future__ import annotations

import copy
from typing import Any, Literal, overload

import numpy as np

from . import _core
from .errors import InvalidInputError
from .observation import PREVIOUS_ACTION

#: Controller names, in the order of the Rust core's ``CONTROLLER_NAMES`` (the one source).
NAMES: tuple[str, ...] = tuple(_core.CONTROLLER_NAMES)
#: Gain presets (``realistic`` is the default), checked by the core.
PRESETS: tuple[str, ...] = tuple(_core.PRESETS)
DEFAULT_PRESET = PRESETS[0]


def _obs32(obs: Any, ndim: int) -> np.ndarray:
    o = np.ascontiguousarray(obs, dtype=np.float32)
    if o.ndim != ndim:
        raise InvalidInputError(f"obs: expected {ndim}-D observations, got shape {o.shape}")
    return o


class CoreController:
    """A controller of the Rust core by name (one of `NAMES` or `TWO_LOOP_NAMES`): the
    sliding-mode laws, INDI, the nominal-model MPC and the two-loop attitude controllers."""

    kind: str = ""

    def __init__(
        self, name: str | None = None, preset: str = DEFAULT_PRESET, **gains: float
    ) -> None:
        name = self.kind if name is None else name
        # the core checks the name, the preset and the gains
        self._core = _core.Controller(name, gains, preset)
        self.name = name
        self.preset = preset
        self._gains = dict(gains)

    def __copy__(self) -> CoreController:
        """An independent copy with the same state (pickle and deepcopy are exact too)."""
        return copy.deepcopy(self)

    def reset(self) -> None:
        """Clears integrals, adaptive weights and observer states."""
        self._core.reset()

    def __call__(self, obs: Any) -> np.ndarray:
        """Action (3,) for one observation."""
        return self._core.act(_obs32(obs, 1))

    def gains(self) -> dict[str, float]:
        return self._core.gains()

    def diagnostics(self) -> dict[str, float]:
        return self._core.diagnostics()

    def batched(self, n: int) -> BatchController:
        """``n`` (1 ≤ n ≤ ``MAX_BATCH_SIZE``) fresh controllers with the same preset and gains,
        acting on (n, dim) observations."""
        return BatchController(self.name, n, preset=self.preset, **self._gains)

    def __repr__(self) -> str:
        args = [f"preset={self.preset!r}"] + [f"{k}={v}" for k, v in self._gains.items()]
        return f"{type(self).__name__}({', '.join(args)})"


class BatchController:
    """``n`` controllers of one kind, one per sub-env; the step releases the GIL."""

    def __init__(self, name: str, n: int, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        self._core = _core.ControllerBatch(name, n, gains, preset)
        self.name = name
        self.preset = preset

    def __copy__(self) -> BatchController:
        return copy.deepcopy(self)

    def reset(self) -> None:
        self._core.reset()

    def __call__(self, obs: Any) -> np.ndarray:
        return self._core.act(_obs32(obs, 2))

    def __len__(self) -> int:
        return len(self._core)


class SlidingModeController(CoreController):
    """A controller of the terminal-sliding-mode family (TSMC and its disturbance estimators)."""


class TSMC(SlidingModeController):
    """Integral terminal sliding-mode control on the nominal model."""

    kind = "tsmc"

    def __init__(self, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        super().__init__(None, preset, **gains)


class TSMCRBF(SlidingModeController):
    """TSMC with an RBF neural-network observer of the lumped disturbance (the paper's structure):
    online weights, centres and widths, an adaptive robust term for the approximation error and
    projection of every estimate (``src/controllers/rbf.rs``)."""

    kind = "tsmc_rbf"

    def __init__(self, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        super().__init__(None, preset, **gains)


class TSMCRBFFixed(SlidingModeController):
    """The first TSMC + RBF: fixed centres on an (α, β) grid, weights driven by s alone
    (``src/controllers/rbf_fixed.rs``); kept to measure the paper's structure against."""

    kind = "tsmc_rbf_fixed"

    def __init__(self, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        super().__init__(None, preset, **gains)


class TSMCSMDO(SlidingModeController):
    """TSMC with a super-twisting sliding-mode disturbance observer per channel."""

    kind = "tsmc_smdo"

    def __init__(self, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        super().__init__(None, preset, **gains)


class INDI(CoreController):
    """Incremental nonlinear dynamic inversion: u = u_f + G⁻¹(ω̇_ref − K e − ω̇_f), with the
    measured rates and surfaces through one second-order filter (``src/controllers/indi.rs``,
    docs/controllers.md). It inverts only the nominal effectiveness G and measures the rest."""

    kind = "indi"

    def __init__(self, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        super().__init__(None, preset, **gains)


class TrimHold:
    """The zero-input reference: holds the trim deflection of the reset observation."""

    stateless = False

    def __init__(self) -> None:
        self._a: np.ndarray | None = None

    def reset(self) -> None:
        self._a = None

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        o = np.asarray(obs)
        if self._a is None:
            self._a = o[..., PREVIOUS_ACTION].astype(np.float64).copy()
        return self._a


#: Name of the oracle floor, the planner with privileged information (not ranked).
ORACLE = _core.ORACLE_NAME
#: Name of TSMC on the true model (privileged, not ranked).
TSMC_ORACLE = _core.TSMC_ORACLE_NAME


def _truth_source(env: Any, what: str) -> Any:
    source = getattr(env, "unwrapped", env)
    truth = getattr(source, "truth", None)
    if not callable(truth):
        raise InvalidInputError(f"env: {type(env).__name__} has no truth() accessor for {what}")
    return source


def _env_core(env: Any, what: str) -> Any:
    """The core ``Env`` or ``EnvBatch`` behind ``env`` (a core object itself, an
    [`HSVCentroidEnv`][hsv_env.envs.HSVCentroidEnv] or [`HSVCentroidVectorEnv`][hsv_env.vector.HSVCentroidVectorEnv], or
    a wrapper of one)."""
    if isinstance(env, (_core.Env, _core.EnvBatch)):
        return env
    core = getattr(getattr(env, "unwrapped", env), "_core", None)
    if not isinstance(core, (_core.Env, _core.EnvBatch)):
        raise InvalidInputError(
            f"env: {what} plans on the plant of an HSVCentroidEnv, an HSVCentroidVectorEnv or a "
            f"core Env/EnvBatch, got {type(env).__name__}"
        )
    return core


class Oracle:
    """The oracle floor of docs/benchmark.md §4: a receding-horizon planner with privileged
    information (``src/planner.rs``). At each control step it copies the plant it flies (the
    true state and actuators, the shift's law and its future jumps, the model errors, the fault,
    the delay line with the commands still in it, the reference's future), optimises the
    benchmark's own objective over a horizon by Gauss–Newton on those copies, applies the
    first action and plans again from the shifted plan. It sees no sensor noise. Listed in every
    table, never ranked: each entry's excess over it is the room left to win.

    It is built with the env it flies: an [`HSVCentroidEnv`][hsv_env.envs.HSVCentroidEnv] (or a wrapper
    of it), an [`HSVCentroidVectorEnv`][hsv_env.vector.HSVCentroidVectorEnv] (one planner per sub-env, planned
    in parallel with the GIL released) or a core ``Env``/``EnvBatch``. Unbound (``Oracle()``,
    ``make("oracle")``), it is a recipe: [`for_env`][hsv_env.controllers.Oracle.for_env] binds a copy, which is what the suite
    runners of [`hsv_env.evaluation`][hsv_env.evaluation] do with the env they create; calling an unbound oracle
    raises. Keyword settings are those of ``_core.PLANNER_KEYS`` ([`settings`][hsv_env.controllers.Oracle.settings] lists them).

    >>> from hsv_env import controllers
    >>> from hsv_env.envs import HSVCentroidEnv
    >>> env = HSVCentroidEnv(severity="severe")
    >>> obs, _ = env.reset(seed=3)
    >>> oracle = controllers.Oracle(env)
    >>> oracle(obs).shape
    (3,)
    """

    def __init__(self, env: Any = None, **settings: Any) -> None:
        _core.Planner(settings)  # the core checks the settings
        self.name = ORACLE
        self._settings = dict(settings)
        self._env: Any = None
        self._core: Any = None
        if env is not None:
            core = _env_core(env, "the oracle")
            n = core.num_envs if isinstance(core, _core.EnvBatch) else None
            self._env = core
            self._core = _core.Planner(settings, n)

    def for_env(self, env: Any) -> Oracle:
        """A fresh oracle with these settings, bound to ``env``."""
        return type(self)(env, **self._settings)

    def settings(self) -> dict[str, Any]:
        """Every planner setting with its value."""
        return dict(_core.Planner(self._settings).config())

    def stats(self) -> tuple[int, int]:
        """(planning steps, rollouts) since the last reset (the planner's cost)."""
        return (0, 0) if self._core is None else tuple(self._core.stats())

    def reset(self) -> None:
        if self._core is not None:
            self._core.reset()

    def batched(self, n: int) -> Oracle:
        """Itself, when bound to an env of ``n`` sub-envs."""
        if not isinstance(self._env, _core.EnvBatch) or self._env.num_envs != n:
            raise InvalidInputError(
                f"{self.name}: bind it to an env of {n} sub-envs first "
                f"(Oracle(env) or for_env(env))"
            )
        return self

    def __call__(self, obs: Any) -> np.ndarray:
        if self._core is None:
            raise InvalidInputError(
                f"{self.name}: it plans on the plant of an env; build it with "
                f"{type(self).__name__}(env), or bind it with for_env(env)"
            )
        if isinstance(self._env, _core.EnvBatch):
            return self._core.act_batch(self._env)
        return self._core.act(self._env)

    def __repr__(self) -> str:
        args = [f"{k}={v!r}" for k, v in self._settings.items()]
        return f"{type(self).__name__}({', '.join(args)})"


class TSMCOracle:
    """TSMC (the same law, preset and gains) whose nominal model is replaced by the TRUE one of
    the plant it flies (true shift and I_C, true aerodynamic and density factors), with the
    same sensors and observation as every entry: what a true model buys TSMC's law
    (docs/benchmark.md §4). Privileged, so listed and never ranked; not a floor (the adaptive
    entries beat it, and its static allocation cannot fly a stuck elevon).

    It is built with the env it flies, whose truth it reads through one accessor,
    ``env.truth()`` (never through the observation): an [`HSVCentroidEnv`][hsv_env.envs.HSVCentroidEnv]
    (or a wrapper of it), an [`HSVCentroidVectorEnv`][hsv_env.vector.HSVCentroidVectorEnv] or a core
    ``EnvBatch``. Unbound (``TSMCOracle()``), it is a recipe: [`for_env`][hsv_env.controllers.TSMCOracle.for_env] binds a copy.

    >>> from hsv_env import controllers
    >>> from hsv_env.envs import HSVCentroidEnv
    >>> env = HSVCentroidEnv(severity="severe")
    >>> obs, _ = env.reset(seed=3)
    >>> controllers.TSMCOracle(env)(obs).shape
    (3,)
    """

    def __init__(self, env: Any = None, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        _core.Controller(TSMC_ORACLE, gains, preset)  # the core checks the preset and the gains
        self.name = TSMC_ORACLE
        self.preset = preset
        self._gains = dict(gains)
        self._env = env
        self._truth: Any = None
        self._core: Any = None
        if env is not None:
            truth = _truth_source(env, "tsmc_oracle").truth
            self._truth = truth
            t = np.asarray(truth())
            if t.ndim == 2:
                self._core = _core.ControllerBatch(TSMC_ORACLE, t.shape[0], gains, preset)
            else:
                self._core = _core.Controller(TSMC_ORACLE, gains, preset)

    def for_env(self, env: Any) -> TSMCOracle:
        """A fresh TSMC oracle with this preset and gains, bound to ``env``."""
        return TSMCOracle(env, self.preset, **self._gains)

    def gains(self) -> dict[str, float]:
        return _core.Controller(TSMC_ORACLE, self._gains, self.preset).gains()

    def reset(self) -> None:
        if self._core is not None:
            self._core.reset()

    def batched(self, n: int) -> TSMCOracle:
        """Itself, when bound to an env of ``n`` sub-envs."""
        if (
            self._core is None
            or not isinstance(self._core, _core.ControllerBatch)
            or len(self._core) != n
        ):
            raise InvalidInputError(
                f"tsmc_oracle: bind it to an env of {n} sub-envs first "
                "(TSMCOracle(env) or for_env(env))"
            )
        return self

    def __call__(self, obs: Any) -> np.ndarray:
        if self._core is None:
            raise InvalidInputError(
                "tsmc_oracle: it flies the truth of an env; build it with TSMCOracle(env), or "
                "bind it with for_env(env)"
            )
        o = np.ascontiguousarray(obs, dtype=np.float32)
        return self._core.act(o, np.ascontiguousarray(self._truth(), dtype=np.float64))

    def __repr__(self) -> str:
        args = [f"preset={self.preset!r}"] + [f"{k}={v}" for k, v in self._gains.items()]
        return f"TSMCOracle({', '.join(args)})"


#: Every name [`make`][hsv_env.controllers.make] builds: the ranked controllers, then the privileged ones (the oracle
#: planner and TSMC on the true model, both bound to the env they fly with ``for_env``).
#: The two-loop attitude controllers of HSVCentroidAttitude-v0 (docs/attitude.md): an outer
#: loop (``attitude:`` terminal sliding mode, ``attitude_p:`` proportional) through the inverse
#: of the wind-axis kinematics over an inner rate controller (``src/controllers/attitude.rs``).
TWO_LOOP_NAMES: tuple[str, ...] = tuple(_core.TWO_LOOP_NAMES)
MAKE_NAMES: tuple[str, ...] = (*NAMES, ORACLE, TSMC_ORACLE, *TWO_LOOP_NAMES)

_CLASSES = {
    "tsmc": TSMC, "tsmc_rbf": TSMCRBF, "tsmc_rbf_fixed": TSMCRBFFixed, "tsmc_smdo": TSMCSMDO,
    "indi": INDI,
}  # fmt: skip


@overload
def make(name: Literal["oracle"], preset: str = ..., **gains: Any) -> Oracle: ...
@overload
def make(name: Literal["tsmc_oracle"], preset: str = ..., **gains: Any) -> TSMCOracle: ...
@overload
def make(name: str, preset: str = ..., **gains: Any) -> CoreController: ...
def make(name: str, preset: str = DEFAULT_PRESET, **gains: Any) -> Any:
    """A controller by name (one of `MAKE_NAMES`) with a gain preset (``"realistic"`` or
    ``"ideal"``) and gain overrides (the keys of ``gains()``), e.g.

    >>> from hsv_env import controllers
    >>> ctrl = controllers.make("tsmc_smdo", l_p=50.0)
    >>> ctrl.gains()["l_p"], ctrl.gains()["eps0"]
    (50.0, 0.0084)
    >>> controllers.make("tsmc_smdo", preset="ideal").gains()["eps0"]
    0.0013
    """
    if not isinstance(name, str) or name not in MAKE_NAMES:
        raise InvalidInputError(f"controller: {name!r} is not one of {', '.join(MAKE_NAMES)}")
    if preset not in PRESETS:
        raise InvalidInputError(f"preset: {preset!r} is not one of {', '.join(PRESETS)}")
    if name == ORACLE:
        # the planner has no gains to preset: it plans on the plant itself (unbound until an
        # env is given, see Oracle.for_env)
        return Oracle(None, **gains)
    if name == TSMC_ORACLE:
        return TSMCOracle(None, preset, **gains)
    cls = _CLASSES.get(name)
    if cls is None:
        return CoreController(name, preset, **gains)
    return cls(preset, **gains)


__all__ = [
    "INDI", "MAKE_NAMES", "NAMES", "TWO_LOOP_NAMES", "ORACLE", "Oracle", "PRESETS", "TSMC_ORACLE", "TSMCOracle", "TSMC", "TSMCRBF", "TSMCRBFFixed", "TSMCSMDO",
    "BatchController", "CoreController", "SlidingModeController", "TrimHold", "make",
]  # fmt: skip
