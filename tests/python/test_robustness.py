"""Robustness of the library surface: interrupts, seeds, spaces, options and coercions. Each
test failed (or hung) before its fix. Tests that could hang run in a subprocess with a timeout."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import hsv_env
from hsv_env import _core
from hsv_env.errors import InvalidInputError

ROOT = Path(__file__).resolve().parents[2]


def _python(code: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT)  # fmt: skip


@pytest.mark.parametrize("substeps,steps", [(2, 10**7), (1000, 10**5)])
def test_simulator_run_honours_ctrl_c_at_a_step_boundary(substeps, steps):
    code = f"""
    import os, signal, threading, time, math
    import numpy as np
    from hsv_env.simulator import Simulator
    sim = Simulator(substeps={substeps})
    threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
    t0 = time.perf_counter()
    try:
        sim.run([0.0, 0.0, 0.0], {steps})
    except KeyboardInterrupt:
        waited = time.perf_counter() - t0 - 0.3
    else:
        raise SystemExit("run finished without the interrupt")
    k = sim.time / 0.01
    assert waited < 2.0, waited  # was 10 s and 66 s
    assert 0 < k < {steps} and abs(k - round(k)) < 1e-6, k  # kept progress, a step boundary
    assert np.isfinite(sim._core.state_vector()).all()
    sim.run([0.0, 0.0, 0.0], 3)  # still usable
    print("ok", waited, k)
    """
    r = _python(code, timeout=200)
    assert r.returncode == 0 and "ok" in r.stdout, r.stdout + r.stderr[-2000:]


# -- vector env, SB3 adapter, reset seeds, set_options --------------------------------------
def test_vector_env_seeds_do_not_wrap():
    from hsv_env.sb3 import HSVVecEnv
    from hsv_env.vector import HSVCentroidVectorEnv

    venv = HSVCentroidVectorEnv(3)
    with pytest.raises(InvalidInputError, match="seed"):
        venv.reset(seed=2**64 - 2)  # sub-env 2 flew reset(seed=0)
    venv.reset(seed=2**64 - 3)  # seed + 2 = 2**64 - 1: the last valid one
    with pytest.raises(InvalidInputError, match="seed"):
        HSVVecEnv(3, seed=2**64 - 2)  # the constructor agrees with HSVVecEnv.seed
    with pytest.raises(InvalidInputError, match="seed"):
        HSVVecEnv(3).seed(2**64 - 2)
    HSVVecEnv(3, seed=2**64 - 3).reset()
    with pytest.raises(InvalidInputError, match="seed"):
        _core.EnvBatch(None, 3, 2**64 - 1, 10, "SameStep")


def test_sb3_set_attr_cannot_change_the_observation_space():
    from hsv_env.sb3 import HSVVecEnv

    venv = HSVVecEnv(2, seed=0)
    with pytest.raises(InvalidInputError, match="observation space"):
        venv.set_attr("observe_shift", True)
    assert venv.reset().shape == (2, 25) == (2, *venv.observation_space.shape)
    venv.set_attr("severity", "severe")  # a key that keeps the space still works
    assert venv.reset().shape == (2, 25)


def test_reset_accepts_numpy_integer_seeds_and_checks_before_the_core():
    env = hsv_env.HSVCentroidEnv()
    a, _ = env.reset(seed=np.int64(7))
    b, _ = env.reset(seed=7)
    assert np.array_equal(a, b)
    env.reset(seed=3)
    before = env.unwrapped._core.last_observation().copy()
    for bad in (-1, 2**64, 1.5, True, np.array(7)):
        with pytest.raises(InvalidInputError, match="seed"):
            env.reset(seed=bad)
        assert np.array_equal(env.unwrapped._core.last_observation(), before)


def test_set_options_is_dropped_after_a_failed_reset():
    from hsv_env.sb3 import HSVVecEnv

    venv = HSVVecEnv(2, seed=0)
    venv.set_options({"shift": {"profile": "bogus"}})
    with pytest.raises(InvalidInputError, match="shift.profile"):
        venv.reset()
    assert venv.reset().shape == (2, 25)  # failed again and again before


# -- coercions ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "value", [np.array(True), np.array(0.05), np.array("0.05"), np.array([0.05])]
)
def test_numpy_arrays_are_not_scalars(value):
    with pytest.raises(InvalidInputError, match="kappa"):
        hsv_env.HSVCentroidEnv(kappa=value)


@pytest.mark.parametrize("value", [{0.1, 0.0, -0.1}, bytearray(b"abc"), range(3), "abc", b"abc"])
def test_unordered_or_byte_sequences_are_not_vectors(value):
    env = hsv_env.HSVCentroidEnv()
    env.reset(seed=0)
    with pytest.raises(InvalidInputError, match="action"):
        env.step(value)
    with pytest.raises(InvalidInputError, match="shift.vector"):
        env.reset(options={"shift": {"profile": "step", "vector": value}})


def test_obs_noise_length_matches_the_observation():
    with pytest.raises(InvalidInputError, match="obs_noise"):
        hsv_env.HSVCentroidEnv(obs_noise=[0.1] * 28)  # three entries would be ignored
    with pytest.raises(InvalidInputError, match="obs_noise"):
        hsv_env.HSVCentroidEnv(obs_noise=[0.1] * 25, observe_shift=True)
    hsv_env.HSVCentroidEnv(obs_noise=[0.1] * 28, observe_shift=True)
    hsv_env.HSVCentroidEnv(obs_noise=[0.1] * 25)
    hsv_env.HSVCentroidEnv(obs_noise=0.1, observe_shift=True)


# -- smaller ones ---------------------------------------------------------------------------
def test_closed_envs_refuse_to_step():
    from gymnasium.error import ClosedEnvironmentError

    from hsv_env.sb3 import HSVVecEnv
    from hsv_env.vector import HSVCentroidVectorEnv

    venv = HSVVecEnv(2, seed=0)
    venv.reset()
    venv.close()
    with pytest.raises(ClosedEnvironmentError):
        venv.step(np.zeros((2, 3), np.float32))
    with pytest.raises(ClosedEnvironmentError):
        venv.reset()
    single = hsv_env.HSVCentroidEnv()
    single.reset(seed=0)
    single.close()
    with pytest.raises(ClosedEnvironmentError):
        single.step(np.zeros(3, np.float32))
    with pytest.raises(ClosedEnvironmentError):
        single.reset(seed=0)
    native = HSVCentroidVectorEnv(2)
    native.reset(seed=0)
    native.close()
    with pytest.raises(ClosedEnvironmentError):
        native.step(np.zeros((2, 3), np.float32))


def test_env_method_argument_errors_are_clean():
    from hsv_env.sb3 import HSVVecEnv

    venv = HSVVecEnv(2, seed=0)
    for args in [("set_wrapper_attr",), ("set_wrapper_attr", "x"), ("get_wrapper_attr",),
                 ("get_wrapper_attr", 3), ("scenario", 1)]:  # fmt: skip
        with pytest.raises(InvalidInputError, match="env_method"):
            venv.env_method(*args)
    assert venv.env_method("get_wrapper_attr", "severity") == [venv.get_attr("severity")[0]] * 2


@pytest.mark.parametrize("mode", [None, 3, "nextstep", "Bogus"])
def test_autoreset_mode_errors_name_the_key(mode):
    from hsv_env.vector import HSVCentroidVectorEnv

    with pytest.raises(InvalidInputError, match="autoreset_mode"):
        HSVCentroidVectorEnv(2, autoreset_mode=mode)


def test_unpickled_env_core_must_match_its_keywords():
    import pickle

    env = hsv_env.HSVCentroidEnv()
    env.reset(seed=0)
    state = env.__getstate__()
    state["core"] = _core.Env({"observe_shift": True}, 0)
    twin = hsv_env.HSVCentroidEnv.__new__(hsv_env.HSVCentroidEnv)
    with pytest.raises(InvalidInputError, match="state"):
        twin.__setstate__(state)
    pickle.loads(pickle.dumps(env))  # an honest pickle still round-trips


def test_the_documented_initial_alpha_range_is_flyable():
    doc = _core.RESET_OPTIONS["initial"]["alpha"][2]
    lo, hi = (float(x) for x in doc.split("[", 1)[1].split("]", 1)[0].split(","))
    env = hsv_env.HSVCentroidEnv()
    for alpha in (lo, hi):
        for seed in range(20):  # -4 (documented before) failed trim at every seed, -3.5 at 13 of 20
            env.reset(seed=seed, options={"initial": {"alpha": alpha}})
    with pytest.raises(InvalidInputError, match="initial.alpha"):
        env.reset(seed=0, options={"initial": {"alpha": lo - 0.5}})


@pytest.mark.parametrize("var,value,match", [
    ("HSV_ENV_THREADS", "99999", "HSV_ENV_THREADS=99999 exceeds"),  # started 256 threads
    ("HSV_ENV_THREADS", "many", "HSV_ENV_THREADS='many' is not a positive integer"),
])  # fmt: skip
def test_environment_settings_that_cannot_be_honoured_are_reported(var, value, match):
    import os

    code = """
    import os, warnings
    warnings.simplefilter("always")
    with warnings.catch_warnings(record=True) as w:
        import hsv_env
    from hsv_env import _core
    assert 1 <= _core.BATCH_THREADS <= (os.cpu_count() or 1), _core.BATCH_THREADS
    print([str(x.message) for x in w if issubclass(x.category, RuntimeWarning)])
    """
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT, env={**os.environ, var: value})  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert match in r.stdout, r.stdout


@pytest.mark.parametrize("value", ["avx9000", "AVX2", "sse"])
def test_an_unknown_simd_path_is_refused_at_import(value):
    import os

    code = """
    try:
        import hsv_env
    except ValueError as e:
        print(type(e).__name__, e)
    else:
        print("imported", hsv_env._core.SIMD_PATH)
    """
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT, env={**os.environ, "HSV_ENV_SIMD": value})  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    want = (f'InvalidInputError invalid HSV_ENV_SIMD: unknown instruction set "{value}"; '
            "valid: scalar, avx2, avx512")  # fmt: skip
    assert r.stdout.strip() == want, r.stdout


def test_a_named_simd_path_is_taken_without_calibration():
    import os

    code = "import hsv_env; print(hsv_env._core.SIMD_PATH)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       cwd=ROOT, env={**os.environ, "HSV_ENV_SIMD": "scalar"})  # fmt: skip
    assert r.returncode == 0 and r.stdout.strip() == "scalar", r.stderr[-2000:]
