"""The oracle floor and the tuning split (docs/benchmark.md §3.3, §4)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest

import hsv_env
from hsv_env import _core, controllers, entries, suites, tuning
from hsv_env import evaluation as ev
from hsv_env.envs import HSVCentroidEnv
from hsv_env.errors import InvalidInputError
from hsv_env.vector import HSVCentroidVectorEnv

ROOT = Path(hsv_env.__file__).resolve().parents[1]
while not (ROOT / "pyproject.toml").exists() and ROOT != ROOT.parent:
    ROOT = ROOT.parent


def test_truth_accessor_layout_and_values() -> None:
    env = HSVCentroidEnv(severity="severe")
    env.reset(seed=5, options={"shift": {"onset": 1.0}})
    for _ in range(300):
        env.step(np.zeros(3))
    t = env.truth()
    assert t.shape == (_core.TRUTH_DIM,) == (len(_core.TRUTH_FIELDS),)
    f = dict(zip(_core.TRUTH_FIELDS, t, strict=True))
    sc = env.scenario
    assert [f["aero_lift"], f["aero_drag"], f["aero_side"], f["aero_roll"], f["aero_pitch"], f["aero_yaw"]] \
        == pytest.approx(sc["uncertainty"]["aero"])  # fmt: skip
    assert f["density"] == pytest.approx(sc["uncertainty"]["density"])
    assert np.abs(t[:3]).max() > 0  # shifted after the onset
    inertia = t[3:12].reshape(3, 3)
    assert np.allclose(inertia, inertia.T) and np.all(np.linalg.eigvalsh(inertia) > 0)


def test_the_observation_carries_no_truth() -> None:
    # the oracle reads env.truth(), not the observation: the observation layout has no truth entry
    assert not set(_core.TRUTH_FIELDS) & set(_core.OBS_NAMES[: _core.OBS_DIM])


@pytest.mark.parametrize("name", [controllers.ORACLE, controllers.TSMC_ORACLE])
def test_oracle_single_vector_and_batched_runs_agree(name: str) -> None:
    suite = ev.select(ev.load_suite("public"), severities=["severe"], per_severity=3)
    eps = suite["episodes"]
    batched = ev.run_suite(controllers.make(name), suite)
    single = [ev.run_episode(controllers.make(name), ep) for ep in eps]
    for b, s in zip(batched, single, strict=True):
        assert b.metrics["rms_after_onset"] == s.metrics["rms_after_onset"]
    tsmc = ev.run_suite(controllers.make("tsmc"), suite)
    # the true model helps on a severe shift
    assert np.mean([r.metrics["rms_after_onset"] for r in batched]) < np.mean(
        [r.metrics["rms_after_onset"] for r in tsmc]
    )


def test_the_floor_beats_every_baseline_on_tuning_episodes() -> None:
    # tuning episodes (the split of docs/benchmark.md §3.3), a severe shift: the planner with
    # privileged information is below every ranked controller, episode by episode
    eps = [e for e in suites.build("tune", per_group=3)["episodes"] if e["severity"] == "severe"]
    suite = {"name": "tune", "episodes": eps}
    floor = ev.run_suite(controllers.make("oracle"), suite)
    assert all(r.success for r in floor)
    for name in ("tsmc", "tsmc_smdo", "indi", "mpc", "tsmc_oracle"):
        other = ev.run_suite(controllers.make(name), suite)
        for f, o in zip(floor, other, strict=True):
            assert f.metrics["rms_after_onset"] < o.metrics["rms_after_onset"], (name, f.id)


def test_make_builds_every_name_and_refuses_the_rest() -> None:
    for name in controllers.MAKE_NAMES:
        assert controllers.make(name).name == name
    with pytest.raises(InvalidInputError, match="oracle.*tsmc_oracle"):
        controllers.make("orcale")
    # unbound, the oracle refuses to act instead of returning a silent zero
    with pytest.raises(InvalidInputError, match="for_env"):
        controllers.make("oracle")(np.zeros(_core.OBS_DIM, np.float32))
    with pytest.raises(InvalidInputError, match="unknown key"):
        controllers.Oracle(horizon=3)


def test_oracle_batched_matches_single_in_the_vector_env() -> None:
    venv = HSVCentroidVectorEnv(num_envs=3, severity="severe")
    obs, _ = venv.reset(seed=11)
    oracle = controllers.Oracle(venv)
    singles = []
    for i in range(3):
        env = HSVCentroidEnv(severity="severe")
        env.reset(seed=11 + i)
        singles.append((env, controllers.Oracle(env)))
    for _ in range(15):
        a = oracle(obs)
        for i, (env, o) in enumerate(singles):
            ai = o(None)
            assert np.array_equal(ai, a[i])
            env.step(ai)
        obs, *_ = venv.step(a)
    steps, rollouts = oracle.stats()
    assert steps == 45 and rollouts > steps


def test_oracle_in_the_vector_env() -> None:
    venv = HSVCentroidVectorEnv(num_envs=4, severity="severe")
    obs, _ = venv.reset(seed=7)
    oracle = controllers.Oracle(venv)
    oracle.reset()
    for _ in range(50):
        a = oracle(obs)
        assert a.shape == (4, 3) and np.all(np.isfinite(a))
        obs, *_ = venv.step(a)
    venv.close()


def test_oracle_needs_an_env_and_only_it_takes_the_truth() -> None:
    with pytest.raises(InvalidInputError, match="oracle"):
        controllers.Oracle()(np.zeros(_core.OBS_DIM, np.float32))
    with pytest.raises(InvalidInputError, match="tsmc_oracle"):
        controllers.TSMCOracle()(np.zeros(_core.OBS_DIM, np.float32))
    with pytest.raises(InvalidInputError, match="env"):
        controllers.Oracle(object())
    env = HSVCentroidEnv()
    obs, _ = env.reset(seed=1)
    with pytest.raises(hsv_env.HSVError, match="truth"):
        _core.Controller("tsmc").act(obs, env.truth())
    assert (
        controllers.TSMCOracle(preset="ideal").gains()
        == controllers.make("tsmc", preset="ideal").gains()
    )


def test_entry_registry_lists_every_core_controller_and_the_oracle() -> None:
    assert set(_core.CONTROLLER_NAMES) <= set(entries.NAMES)
    assert entries.ORACLE in entries.NAMES and not entries.ENTRIES[entries.ORACLE].ranked
    assert not entries.ENTRIES[entries.TSMC_ORACLE].ranked and entries.ENTRIES["mpc"].ranked
    assert entries.REFERENCE in entries.NAMES


# --------------------------------------------------------------------------- the tuning split
def test_seed_ranges_of_suites_and_tuning_episodes_are_disjoint() -> None:
    for name in suites.SHIPPED:
        s = ev.load_suite(name)
        seeds = [ep["seed"] for ep in s["episodes"]]
        assert max(seeds) < suites.SHIPPED_SEED_MAX <= suites.TUNING_SEED_MIN
    tune = suites.build("tune", per_group=2)
    assert min(ep["seed"] for ep in tune["episodes"]) >= suites.TUNING_SEED_MIN
    from hsv_env.train.ppo import VALIDATION_SEED_BASE

    assert VALIDATION_SEED_BASE >= suites.TUNING_SEED_MIN


def test_loader_refuses_shipped_suites_while_tuning() -> None:
    shipped = ev.load_suite("public")
    with tuning.tuning("a test"):
        for name in suites.SHIPPED:
            with pytest.raises(InvalidInputError, match="shipped test suite"):
                ev.load_suite(name)
        with pytest.raises(InvalidInputError, match="shipped test suite"):
            ev.load_suite(Path(hsv_env.__file__).parent / "suites" / "public.json")
        with pytest.raises(InvalidInputError, match="not a tuning episode"):
            ev.run_suite(controllers.make("tsmc"), ev.select(shipped, per_severity=1))
        with pytest.raises(InvalidInputError, match="not a tuning episode"):
            ev.run_batched(controllers.make("tsmc"), shipped["episodes"][:1])
        # tuning episodes fly
        tune = suites.build("tune", per_group=1)
        assert len(ev.run_suite(controllers.make("tsmc"), tune)) == 4
    assert tuning.active() is None
    assert len(ev.select(ev.load_suite("public"), per_severity=1)["episodes"]) == 4  # outside: fine


#: Scripts that choose something (gains, hyperparameters, checkpoints, seeds).
TUNING_SCRIPTS = (
    "python/hsv_env/train/ppo.py",
    "python/hsv_env/train/sweep.py",
    "python/hsv_env/cli/gains.py",
)
_SHIPPED_RE = re.compile("[\"'](" + "|".join(suites.SHIPPED) + ")(\\.json)?[\"']")


@pytest.mark.parametrize("script", TUNING_SCRIPTS)
def test_tuning_scripts_name_no_shipped_suite_and_tune_inside_a_context(script: str) -> None:
    path = ROOT / script
    src = path.read_text()
    tree = ast.parse(src)
    strings = [
        n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
    ]
    hits = [
        s
        for s in strings
        if _SHIPPED_RE.fullmatch(repr(s))
        or s.rstrip("/").endswith(tuple(f"suites/{n}.json" for n in suites.SHIPPED))
    ]
    assert not hits, f"{script} names a shipped suite: {hits}"
    assert "load_suite(" not in src, f"{script} loads a suite by name; tune on the tuning split"
    assert "tuning(" in src, f"{script} does not run inside a tuning context"


def test_the_static_check_can_fail(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text('from hsv_env import evaluation as ev\nsuite = ev.load_suite("public")\n')
    strings = [n.value for n in ast.walk(ast.parse(bad.read_text())) if isinstance(n, ast.Constant)]
    assert any(_SHIPPED_RE.fullmatch(repr(s)) for s in strings)
