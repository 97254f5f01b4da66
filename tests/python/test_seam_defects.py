"""Regression tests of eleven defects of the Rust–Python seam: each failed (or hung, or crashed)
before its fix and passes now. Tests that could hang or abort on a regression run in a
subprocess with a timeout."""

from __future__ import annotations

import copy
import json
import pickle
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import hsv_env
from hsv_env import _core, controllers
from hsv_env.envs import RENDER_HISTORY_LIMIT, HSVCentroidEnv
from hsv_env.errors import HSVError, InvalidInputError
from hsv_env.simulator import Simulator
from hsv_env.vector import HSVCentroidVectorEnv

ROOT = Path(__file__).resolve().parents[2]


def _python(code: str, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True, text=True, timeout=timeout, cwd=ROOT, **kw,
    )  # fmt: skip


def _cli(module: str, *args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", module, *args],
        capture_output=True, text=True, timeout=300, cwd=cwd or ROOT,
    )  # fmt: skip


# 1 ------------------------------------------------------------------------------------------
def test_defect_hang_random_frequency():
    code = """
    import time, numpy as np, hsv_env
    from hsv_env.errors import InvalidInputError
    from hsv_env.simulator import Simulator
    from hsv_env.vector import HSVCentroidVectorEnv
    env = hsv_env.HSVCentroidEnv()
    bad = {"shift": {"profile": "random", "vector": [0.5, 0.1, 0.1], "frequency": 1e17, "onset": 2.0}}
    for f in (1e17, 1e9, 1e308):
        bad["shift"]["frequency"] = f
        try:
            env.reset(options=bad)
            raise SystemExit(f"accepted frequency {f}")
        except InvalidInputError as e:
            assert "shift.frequency" in str(e), e
        try:
            Simulator(shift_profile="random", shift_vector=[0.5, 0.1, 0.1], shift_frequency=f)
            raise SystemExit("Simulator accepted")
        except InvalidInputError:
            pass
    venv = HSVCentroidVectorEnv(num_envs=2)
    try:
        venv.reset(options=bad)
        raise SystemExit("vector env accepted")
    except InvalidInputError:
        pass
    # at the documented bound every step stays fast
    bad["shift"]["frequency"] = _FMAX
    env.reset(options=bad)
    worst = 0.0
    for _ in range(1000):
        t0 = time.perf_counter()
        env.step(np.zeros(3))
        worst = max(worst, time.perf_counter() - t0)
    assert worst < 1.0, worst
    print("ok")
    """.replace("_FMAX", "50.0")
    r = _python(code, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stdout + r.stderr


# 2 ------------------------------------------------------------------------------------------
def test_defect_abort_sizes_are_bounded():
    code = """
    import hsv_env
    from hsv_env import controllers, _core
    from hsv_env.errors import InvalidInputError
    from hsv_env.vector import HSVCentroidVectorEnv
    from hsv_env.sb3 import HSVVecEnv
    from hsv_env.policies import PPOPolicy
    cases = [
        lambda: controllers.make("tsmc").batched(10**8),
        lambda: HSVCentroidVectorEnv(num_envs=10**8),
        lambda: HSVVecEnv(10**8),
        lambda: HSVCentroidVectorEnv(num_envs=1, max_episode_steps=2**40),
        lambda: hsv_env.HSVCentroidEnv(max_episode_steps=2**40),
        lambda: hsv_env.HSVCentroidEnv(substeps=10**6),
        lambda: PPOPolicy(None, {"frame_stack": 10**6}),
        lambda: hsv_env.Simulator().run([0, 0, 0], 10**12),
    ]
    for i, f in enumerate(cases):
        try:
            f()
            raise SystemExit(f"case {i} accepted")
        except InvalidInputError:
            pass
    assert controllers.make("tsmc").batched(_core.MAX_BATCH_SIZE).__len__() == _core.MAX_BATCH_SIZE
    print("ok")
    """
    r = _python(code)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stdout + r.stderr


# 3 ------------------------------------------------------------------------------------------
def test_defect_action_buffer_reuse_and_deepcopy():
    env = HSVCentroidEnv(severity="severe")
    obs, _ = env.reset(seed=3)
    ctrl = controllers.make("tsmc")
    buf = np.zeros(3)
    for _ in range(300):
        buf[:] = ctrl(obs)  # one reused buffer
        obs, *_ = env.step(buf)
    twin, twin_ctrl = copy.deepcopy(env), copy.deepcopy(ctrl)
    twin_obs = obs.copy()
    for _ in range(300):
        buf[:] = ctrl(obs)
        obs, r, term, trunc, _ = env.step(buf)
        a2 = twin_ctrl(twin_obs)
        twin_obs, r2, term2, trunc2, _ = twin.step(a2)
        assert np.array_equal(obs, twin_obs) and r == r2 and term == term2
        if term:
            break


# 4 ------------------------------------------------------------------------------------------
def test_defect_silent_nan_inputs_are_rejected(tmp_path):
    env = HSVCentroidEnv()
    with pytest.raises(InvalidInputError, match="uncertainty.aero"):
        env.reset(options={"uncertainty": {"aero": [1, 1, 1, 1, 0, 1]}})
    with pytest.raises(InvalidInputError, match="kappa"):
        HSVCentroidEnv(kappa=1e-310)
    with pytest.raises(InvalidInputError, match="shift.frequency"):
        env.reset(options={"shift": {"profile": "sine", "frequency": 1e308}})
    # everything at the bounds gives finite observations and rewards within the bounds
    env.reset(options={"uncertainty": {"aero": [0.1] * 6, "density": 0.1}})
    lo = 1 - 1 - 0.05 - 0.2 - 50
    for _ in range(50):
        obs, r, *_ = env.step(np.ones(3))
        assert np.isfinite(obs).all() and lo <= r <= 1
    csv = tmp_path / "nan.csv"
    res = _cli("hsv_env.zero_input", "--kappa", "1e-310", "--csv", str(csv))
    assert res.returncode == 2 and "kappa" in res.stderr and "Traceback" not in res.stderr
    assert not csv.exists()


# 5 ------------------------------------------------------------------------------------------
def test_defect_ppo_nan_observation_is_rejected_before_the_history():
    pytest.importorskip("stable_baselines3")
    from hsv_env.policies import load

    env = HSVCentroidEnv()
    obs, _ = env.reset(seed=0)
    pol, fresh = load(), load()
    bad = obs.copy()
    bad[3] = np.nan
    with pytest.raises(InvalidInputError, match="finite"):
        pol(bad)
    for _ in range(6):  # the next calls are those of a policy that never saw the NaN
        a = pol(obs)
        assert np.array_equal(a, fresh(obs))
        obs, *_ = env.step(a)
    with pytest.raises(InvalidInputError):
        pol(np.zeros(7))


# 6 ------------------------------------------------------------------------------------------
def test_defect_aliased_info_masks():
    venv = HSVCentroidVectorEnv(num_envs=3)
    _, info = venv.reset(seed=0)
    info["_scenario"][:] = False
    _, *_, info2 = venv.step(np.zeros((3, 3)))
    assert info2["_rate"].all() and info2["_t"].all()
    info2["_rate"][:] = False
    assert info2["_t"].all()
    _, *_, info3 = venv.step(np.zeros((3, 3)))
    assert info3["_rate"].all()


# 7 ------------------------------------------------------------------------------------------
def test_defect_set_attr_validates_like_the_constructor():
    from hsv_env.sb3 import HSVVecEnv

    venv = HSVVecEnv(2, seed=0)
    venv.reset()
    with pytest.raises(InvalidInputError, match="max_episode_steps"):
        venv.set_attr("max_episode_steps", 2**32)
    with pytest.raises(InvalidInputError, match="kappa"):
        venv.set_attr("kappa", 2.0)
    assert venv.get_attr("max_episode_steps") == [_core.MAX_EPISODE_STEPS] * 2
    assert venv.reset().shape == (2, hsv_env.OBS_DIM)


# 8 ------------------------------------------------------------------------------------------
def test_defect_exception_classes_and_messages():
    from gymnasium.vector import AutoresetMode

    from hsv_env.sb3 import HSVVecEnv

    env = HSVCentroidEnv()
    venv = HSVCentroidVectorEnv(num_envs=2)
    cases = {
        "seed": [
            lambda: env.reset(seed=2**64),
            lambda: venv.reset(seed=2**64),
            lambda: HSVVecEnv(1, seed=2**64),
            lambda: HSVVecEnv(1).seed(2**64),
        ],
        "num_envs": [lambda: HSVCentroidVectorEnv(num_envs=2**64)],
        "n": [
            lambda: controllers.make("tsmc").batched(-1),
            lambda: controllers.make("tsmc").batched(1.5),
        ],
        "command": [lambda: Simulator().step("abc")],
        "controller": [
            lambda: controllers.SlidingModeController("x"),
            lambda: controllers.make("x"),
        ],
        "autoreset_mode": [lambda: HSVCentroidVectorEnv(num_envs=1, autoreset_mode="bogus")],
    }
    for name, fs in cases.items():
        for f in fs:
            with pytest.raises(InvalidInputError, match=name):
                f()
    assert issubclass(InvalidInputError, ValueError) and issubclass(InvalidInputError, HSVError)
    with pytest.raises(InvalidInputError, match="4294967298"):
        HSVCentroidEnv(substeps=2**32 + 2)
    with pytest.raises(InvalidInputError, match="reference.frequency"):
        env.reset(
            options={
                "reference": {"kind": "sine", "frequency": [1e-10] * 3, "amplitude": [1, 1, 1]}
            }
        )
    with pytest.raises(InvalidInputError, match="None"):
        env.step(None)
    assert (
        AutoresetMode.SAME_STEP
        == HSVCentroidVectorEnv(1, autoreset_mode="SameStep").metadata["autoreset_mode"]
    )


def test_defect_sharing_an_env_across_threads_raises_hsverror():
    venv = HSVCentroidVectorEnv(num_envs=256)
    venv.reset(seed=0)
    stop = threading.Event()
    errors: list[BaseException] = []

    def worker():
        while not stop.is_set():
            try:
                venv.step(np.zeros((256, 3)))
            except BaseException as e:  # noqa: BLE001
                errors.append(e)

    t = threading.Thread(target=worker)
    t.start()
    seen = None
    deadline = time.monotonic() + 30
    try:
        while seen is None and time.monotonic() < deadline:
            try:
                venv.step(np.zeros((256, 3)))
            except HSVError as e:
                seen = e
    finally:
        stop.set()
        t.join()
    assert seen is not None and "thread-safe" in str(seen)
    assert all(isinstance(e, HSVError) for e in errors)


# 9 ------------------------------------------------------------------------------------------
def test_defect_silent_coercions_raise():
    with pytest.raises(InvalidInputError, match="severity_weights"):
        HSVCentroidEnv(severity_weights=[1e308, 1e308, 1, 1])
    with pytest.raises(InvalidInputError, match="lambda_p"):
        controllers.make("tsmc", lambda_p=True)
    env = HSVCentroidEnv()
    env.reset(seed=0)
    venv = HSVCentroidVectorEnv(num_envs=2)
    venv.reset(seed=0)
    for bad in (np.ones(3, dtype=bool), np.array(["1", "0", "0"]), np.ones(3, dtype=complex)):
        with pytest.raises(InvalidInputError, match="action"):
            env.step(bad)
        with pytest.raises(InvalidInputError, match="actions"):
            venv.step(np.stack([bad, bad]))
    with pytest.raises(InvalidInputError, match="obs_noise"):
        HSVCentroidEnv(obs_noise=np.zeros((5, 5)))
    with pytest.raises(InvalidInputError, match="obs_noise"):
        HSVCentroidEnv(obs_noise=[[0.0] * 5] * 5)
    from hsv_env.policies import PPOPolicy

    with pytest.raises(InvalidInputError, match="n"):
        PPOPolicy(None).batched(0)


# 10 -----------------------------------------------------------------------------------------
def _same_steps(a, b, step, n=50):
    for k in range(n):
        assert step(a, k) == step(b, k)


COPIES = (lambda x: pickle.loads(pickle.dumps(x)), copy.deepcopy, copy.copy)


def test_defect_pickling_simulator_controllers_env():
    def built_sim():
        sim = Simulator(shift_profile="random", shift_vector=[0.5, 0.1, 0.1], shift_frequency=5.0)
        for k in range(120):
            sim.step([0.0, -0.04 + 1e-4 * k, 0.0])
        return sim

    def sim_step(s, k):
        s.step([0.001 * k, -0.04, 0.0])
        return s.state_vector.tobytes()

    for make_copy in COPIES:
        sim = built_sim()
        _same_steps(sim, make_copy(sim), sim_step)
    sim = built_sim()
    shallow = copy.copy(sim)
    shallow.step([0, 0, 0])
    assert shallow.time != sim.time  # copy.copy shares nothing

    env = HSVCentroidEnv(severity="severe")
    obs, _ = env.reset(seed=1)
    o3 = np.stack([obs] * 3)

    def gain_of(name):
        return {"indi": "k_p", "mpc": "effort_weight"}.get(name, "lambda_p")  # its own law's gain

    def built(name):
        c = controllers.make(name, **{gain_of(name): 2.0})
        for _ in range(80):
            c(obs)
        b = c.batched(3)
        for _ in range(40):
            b(o3)
        return c, b

    for name in controllers.NAMES:
        for make_copy in COPIES:
            c, b = built(name)
            twin, btwin = make_copy(c), make_copy(b)
            assert twin.gains() == c.gains() and twin.gains()[gain_of(name)] == 2.0
            _same_steps(c, twin, lambda x, k: x(obs * (1 + 1e-3 * k)).tobytes())
            _same_steps(b, btwin, lambda x, k: x(o3 * (1 - 1e-3 * k)).tobytes())

    # the single env: exact pickles, the render history kept and bounded, nothing else kept
    env = HSVCentroidEnv(render_mode="rgb_array")
    env.reset(seed=2)
    for _ in range(30):
        env.step(np.full(3, 0.01))
    twin = pickle.loads(pickle.dumps(env))
    assert len(twin._history) == len(env._history) == 31
    for _ in range(30):
        o1, r1, *_ = env.step(np.full(3, -0.01))
        o2, r2, *_ = twin.step(np.full(3, -0.01))
        assert np.array_equal(o1, o2) and r1 == r2
    plain = HSVCentroidEnv()
    plain.reset(seed=0)
    size0 = len(pickle.dumps(plain))
    for _ in range(1000):
        plain.step(np.zeros(3))
    assert len(pickle.dumps(plain)) < size0 + 1000  # no per-step history (was ~160 B per step)
    assert not hasattr(plain, "_actions")
    env.reset(seed=0)
    for _ in range(RENDER_HISTORY_LIMIT + 5):
        env._history.append({})  # as step appends (fast)
    env.step(np.zeros(3))
    assert len(env._history) == RENDER_HISTORY_LIMIT


# 11 -----------------------------------------------------------------------------------------
def _one_line_error(res: subprocess.CompletedProcess, *needles: str) -> None:
    assert res.returncode == 2, res.stdout + res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert res.stdout == ""
    for n in needles:
        assert n in lines[0], lines[0]


def test_defect_cli_errors_are_one_line_exit_2(tmp_path):
    from hsv_env import bench, zero_input

    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text("{not json")
    schema = tmp_path / "schema.json"
    schema.write_text(json.dumps({"suite": "x", "episodes": [{"id": 1}]}))
    out = tmp_path / "out"
    cases = [
        (["--suite", "missing.json"], "missing.json"),
        (["--suite", "nosuchsuite"], "nosuchsuite"),
        (["--suite", str(corrupt)], "not valid JSON"),
        (["--suite", str(schema)], "schema"),
        (["--controllers", "ppo", "--policy", str(tmp_path / "nope.zip")], "nope.zip"),
        (["--episodes", "0"], "--episodes"),
        (["--episodes", "1", "--track-episode", "no-such-id"], "no-such-id"),
    ]
    for args, needle in cases:
        res = _cli("hsv_env.bench", *args, "--out", str(out))
        _one_line_error(res, needle)
        assert "missing.json.json" not in res.stderr
        assert not out.exists()
    csv = tmp_path / "z.csv"
    _one_line_error(_cli("hsv_env.zero_input", "--csv", "/proc/no/such.csv"), "--csv")
    _one_line_error(
        _cli("hsv_env.zero_input", "--csv", str(csv), "--plot", "/proc/no/such.png"), "--plot"
    )
    assert not csv.exists()  # the CSV is not written when the plot cannot be
    assert zero_input.main(["--kappa", "2"]) == 2 and bench.main(["--episodes", "-1"]) == 2


def test_defect_cli_without_the_train_extra(tmp_path):
    blocker = """
    import importlib.abc, sys
    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name.split(".")[0] in ("stable_baselines3", "sb3_contrib", "torch"):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    sys.meta_path.insert(0, Block())
    """
    code = (
        blocker
        + """
    from hsv_env import policies
    try:
        policies.load()
        raise SystemExit("loaded")
    except ModuleNotFoundError as e:
        assert "pip install hsv_env[train]" in str(e), e
    from hsv_env import bench
    rc = bench.main(["--episodes", "1", "--out", sys.argv[1]])
    assert rc == 0, rc
    print("ok")
    """
    )
    r = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code), str(tmp_path / "b")],
        capture_output=True, text=True, timeout=300, cwd=ROOT,
    )  # fmt: skip
    assert r.returncode == 0 and "ok" in r.stdout, r.stdout + r.stderr
    assert "pip install hsv_env[train]" in r.stderr  # bench names the extra when it skips PPO
    assert "TSMC" in (tmp_path / "b" / "results.md").read_text()


def test_acting_needs_torch_for_the_weights_but_not_sb3():
    code = """
    import importlib.abc, sys
    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name.split(".")[0] in ("stable_baselines3", "sb3_contrib"):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    sys.meta_path.insert(0, Block())
    import numpy as np
    from hsv_env import policies
    print(policies.load("ppo")(np.zeros(25, np.float32)).shape)
    try:
        policies.load("ppo", reference=True)
    except ModuleNotFoundError as e:
        print("reference:", "pip install hsv_env[train]" in str(e))
    """
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                       text=True, timeout=300, cwd=ROOT)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split("\n")[:2] == ["(3,)", "reference: True"], r.stdout
