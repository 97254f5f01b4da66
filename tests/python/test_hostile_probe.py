"""Inputs of a hostile probe: outputs that are devices, FIFOs or links out of their folder,
snapshots of every reachable state, files that never end or never open, configurations that
reach SB3 unchecked. Each one is a one-line error naming the key or path, within a second,
with nothing written or lost. Each test failed before its fix."""

from __future__ import annotations

import copy
import os
import pickle
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hsv_env.errors import InvalidInputError

ROOT = Path(__file__).resolve().parents[2]


def _cli(module: str, *args: str, cwd: Path = ROOT, timeout: float = 300):
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd)  # fmt: skip


def _one_line_error(r: subprocess.CompletedProcess, key: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stdout[-1000:], r.stderr[-2000:])
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in r.stderr, r.stderr[-2000:]


# --------------------------------------------------------------------------- A. data loss
@pytest.mark.parametrize("flag,name", [("--csv", "out.csv"), ("--plot", "out.png")])
def test_scenario_never_replaces_a_fifo_or_a_link_to_a_device(tmp_path, flag, name):
    fifo = tmp_path / name
    os.mkfifo(fifo)
    r = _cli("hsv_env.scenario", "--options", "{}", "--controllers", "tsmc", flag, str(fifo), cwd=tmp_path,
             timeout=60)  # fmt: skip
    assert r.returncode == 2 and flag in r.stderr and "FIFO" in r.stderr, r.stderr[-2000:]
    assert fifo.is_fifo()
    fifo.unlink()
    fifo.symlink_to("/dev/null")
    r = _cli("hsv_env.scenario", "--options", "{}", "--controllers", "tsmc", flag, str(fifo), cwd=tmp_path,
             timeout=60)  # fmt: skip
    assert r.returncode == 2 and "device" in r.stderr, r.stderr[-2000:]
    assert fifo.is_symlink() and os.readlink(fifo) == "/dev/null"


def test_scenario_writes_through_a_link_to_a_file(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    r = _cli("hsv_env.scenario", "--options", "{}", "--controllers", "tsmc", "--csv", str(link), cwd=tmp_path,
             timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert link.is_symlink() and real.read_text().startswith("controller")


def test_campaign_reports_never_leave_their_folder(tmp_path):
    pytest.importorskip("pyarrow")
    from hsv_env import monte_carlo as cp

    out = tmp_path / "c"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    (out / "timing.json").symlink_to(victim)
    fifo = out / "summary.md"
    os.mkfifo(fifo)
    small = dict(controllers="tsmc", episodes=4, severities="moderate", conditions="ideal",
                 chunk=4, batch=4, backend="local", progress=False)  # fmt: skip
    with pytest.raises(InvalidInputError, match="timing.json"):
        cp.run_campaign(**small, out=out)
    assert victim.read_text() == "keep" and fifo.is_fifo()
    assert not (out / "chunks").exists() or not list((out / "chunks").iterdir())


def _faulted_env():
    import gymnasium as gym

    import hsv_env  # noqa: F401 - registers the envs

    env = gym.make("HSVCentroidFaults-v0").unwrapped
    return env


@pytest.mark.parametrize("kind", ["effectiveness", "stuck", "rate_limit"])
def test_a_faulted_env_pickles_after_its_onset(kind):
    env = _faulted_env()
    env.reset(seed=3, options={"fault": {"kind": kind, "surface": "rudder", "onset": 0.1}})
    for _ in range(10):
        env.step(np.zeros(3, dtype=np.float32))
    twin = pickle.loads(pickle.dumps(env))
    a = env.step(np.full(3, 0.1, dtype=np.float32))[0]
    b = twin.step(np.full(3, 0.1, dtype=np.float32))[0]
    assert np.array_equal(a, b)


def test_an_env_stepped_past_truncation_pickles():
    from hsv_env.envs import HSVCentroidEnv

    env = HSVCentroidEnv(max_episode_steps=50)
    env.reset(seed=0)
    for _ in range(51):
        env.step(np.zeros(3, dtype=np.float32))
    twin = pickle.loads(pickle.dumps(env))
    assert copy.deepcopy(twin).step(np.zeros(3, dtype=np.float32))[3]


@pytest.mark.parametrize("suite,force", [("public", False), ("tune", True)])
def test_suites_generate_never_writes_through_a_link_out_of_its_folder(
    tmp_path, monkeypatch, capsys, suite, force
):
    from hsv_env.cli import suites as suites_cmd

    # a stand-in for hsv_env/suites (the real one is never at risk): without --force a link to
    # another file of the package, with --force a link of the tuning split to a shipped suite
    package = tmp_path / "hsv_env" / "suites"
    package.mkdir(parents=True)
    victim = package / "public.json" if force else package.parent / "policy.json"
    victim.write_text("shipped")
    monkeypatch.setattr(suites_cmd, "PACKAGE_DIR", package)
    out = tmp_path / "out"
    out.mkdir()
    (out / f"{suite}.json").symlink_to(victim)
    rc = suites_cmd.main(["--suite", suite, "--per-severity", "1", "--out", str(out),
                          *(["--force"] if force else [])])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2 and f"{suite}.json" in err and "outside" in err, err
    assert victim.read_text() == "shipped"


def test_an_interrupted_training_keeps_the_policy_it_reached(tmp_path):
    import signal

    import yaml

    sys.path.insert(0, str(Path(__file__).parent))
    from test_train_bench import _tiny_config

    cfg = _tiny_config()
    cfg.update(total_timesteps=10**7, checkpoint_freq_steps=0)
    cfg["eval"] = {"freq_steps": 10**7, "per_severity": 1}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(cfg))
    out = tmp_path / "run"
    p = subprocess.Popen([sys.executable, "-m", "hsv_env.train", "--config", str(tmp_path / "c.yaml"),
                          "--out", str(out), "--no-progress"], cwd=tmp_path, text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    assert p.stdout is not None
    for line in p.stdout:  # the untrained policy's validation, then training
        if line.startswith("[eval] steps=0"):
            break
    time.sleep(4)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err[-3000:]
    assert "Traceback" not in err and err.strip().splitlines()[-1].endswith("interrupted"), err
    meta = __import__("json").loads((out / "metadata.json").read_text())
    assert meta["interrupted"] and meta["timesteps"] > 0
    assert (out / "final_model.zip").is_file()
    assert meta["learning_curve"][-1]["timesteps"] == meta["timesteps"]


# --------------------------------------------------------------------------- B. crashes
BAD_SETS = [{"airspeed": [100, 200]}, {"mach": [18, 21]}]


@pytest.mark.parametrize("bad", BAD_SETS)
def test_set_conditions_is_as_strict_as_the_constructor(bad):
    from hsv_env.envs import HSVCentroidEnv
    from hsv_env.sb3 import HSVVecEnv
    from hsv_env.vector import HSVCentroidVectorEnv

    with pytest.raises(InvalidInputError, match="conditions"):
        HSVCentroidEnv(conditions=bad)
    single = HSVCentroidEnv()
    single.reset(seed=0)
    for env in (single, HSVVecEnv(num_envs=2), HSVCentroidVectorEnv(num_envs=2)):
        t0 = time.perf_counter()
        with pytest.raises(InvalidInputError, match="conditions"):
            env.set_conditions(bad)
        assert time.perf_counter() - t0 < 5.0  # refused at once, not after a hang
        c = getattr(env, "conditions", "realistic")
        assert (c() if callable(c) else c) == "realistic"
    vec = HSVVecEnv(num_envs=2, max_episode_steps=3)
    vec.reset()
    with pytest.raises(InvalidInputError):
        vec.set_conditions(bad)
    for _ in range(10):  # autoresets keep working: the set was never taken
        vec.step(np.zeros((2, 3), dtype=np.float32))


@pytest.mark.parametrize("section", [
    {"curriculum": [{"timestep": 100, "conditions": {"mach": [18, 21]}}]},
    {"oversample": {"altitude": [0, 100], "fraction": 0.5}},
    {"oversample": {"altitude": [50000, 70000], "fraction": 0.5}},
])  # fmt: skip
def test_training_distributions_are_checked_before_the_run(section):
    from hsv_env.train.config import TrainConfig

    key = next(iter(section))
    with pytest.raises(ValueError, match=key):
        TrainConfig.from_dict({"total_timesteps": 100, **section})


# --------------------------------------------------------------------------- C. hangs, memory
def _hostile(tmp_path: Path, name: str, kind: str) -> Path:
    """A FIFO, or a link to /dev/zero, named ``name`` in ``tmp_path``."""
    p = tmp_path / name
    if kind == "fifo":
        os.mkfifo(p)
    else:
        p.symlink_to("/dev/zero")
    return p


def _quick(fn, *args, match: str | None = None, **kw) -> InvalidInputError:
    t0 = time.perf_counter()
    with pytest.raises(InvalidInputError, match=match) as e:
        fn(*args, **kw)
    assert time.perf_counter() - t0 < 5.0  # refused at once, not after a hang
    assert len(str(e.value).splitlines()) == 1
    return e.value


@pytest.mark.parametrize("kind", ["fifo", "zero"])
def test_no_reader_hangs_or_reads_without_end(tmp_path, kind):
    from hsv_env import files
    from hsv_env.evaluation import load_suite
    from hsv_env.policies import load, vecnorm, weights
    from hsv_env.train.config import load_config

    for name in ("m.zip", "m.pth"):  # the weights of a model, whatever its sidecar says
        _quick(weights.read_weights, _hostile(tmp_path, name, kind), match="regular file")
    _quick(weights.legacy_model_spec, tmp_path / "m.zip", match="regular file")
    _quick(vecnorm.read, _hostile(tmp_path, "v_vecnormalize.json", kind), match="regular")
    _quick(load_config, _hostile(tmp_path, "c.yaml", kind), match="c.yaml")
    _quick(load_suite, _hostile(tmp_path, "s.json", kind), match="s.json")
    # a sidecar that never ends, beside a real zip
    z = tmp_path / "best_model.zip"
    import zipfile

    with zipfile.ZipFile(z, "w") as f:
        f.writestr("data", "{}")
    _hostile(tmp_path, "best_model.policy.json", kind)
    _quick(load, z, match="regular file")
    _quick(load, tmp_path, match="regular file")  # the run directory
    _quick(files.read_text, _hostile(tmp_path, "t.md", kind), "--update-readme")


def test_a_zip_member_is_bounded_by_what_is_read_not_what_the_header_says(tmp_path, monkeypatch):
    import zipfile

    from hsv_env import files

    z = tmp_path / "m.zip"
    with zipfile.ZipFile(z, "w", compression=zipfile.ZIP_DEFLATED) as f:
        f.writestr("policy.pth", b"\0" * 5_000_000)
    raw = bytearray(z.read_bytes())
    # the central directory and the local header both claim 1000 bytes
    for sig, off in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
        i = raw.index(sig)
        raw[i + off : i + off + 4] = (1000).to_bytes(4, "little")
    z.write_bytes(bytes(raw))
    e = _quick(files.read_zip_member, z, "policy.pth", "policy", 100_000)
    assert "larger than" in str(e) or "corrupt" in str(e)


def test_cli_readers_refuse_fifos_in_one_line(tmp_path):
    fifo = _hostile(tmp_path, "README.md", "fifo")
    for module, args in [
        ("hsv_env.bench", ["--suite", "ideal", "--controllers", "tsmc", "--update-readme", str(fifo),
                           "--out", str(tmp_path / "b")]),
        ("hsv_env.perf", ["--update-readme", str(fifo)]),
        ("hsv_env.bench", ["--suite", str(_hostile(tmp_path, "s.json", "fifo")), "--controllers",
                           "tsmc", "--out", str(tmp_path / "b")]),
        ("hsv_env.train", ["--config", str(_hostile(tmp_path, "c.yaml", "fifo"))]),
    ]:  # fmt: skip
        _one_line_error(_cli(module, *args, cwd=tmp_path, timeout=30), "FIFO")


@pytest.mark.parametrize("text,what", [
    ("a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
     "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nppo: {x: [*c, *c, *c, *c, *c, *c, *c]}\n", "aliases"),
    ("ppo: " + "[" * 100_000 + "]" * 100_000 + "\n", "nested"),
])  # fmt: skip
def test_yaml_bombs_are_one_line_errors(tmp_path, text, what):
    from hsv_env.train.config import load_config

    p = tmp_path / "c.yaml"
    p.write_text("total_timesteps: 10\n" + text)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=what):
        load_config(p)
    assert time.perf_counter() - t0 < 5.0  # refused at once, not after a hang


def test_a_long_extends_chain_is_a_one_line_error(tmp_path):
    from hsv_env.train.config import load_config

    (tmp_path / "c0.yaml").write_text("total_timesteps: 10\n")
    for i in range(1, 3000):
        (tmp_path / f"c{i}.yaml").write_text(f"extends: c{i - 1}.yaml\n")
    with pytest.raises(ValueError, match="extends"):
        load_config(tmp_path / "c2999.yaml")


@pytest.mark.parametrize("values,key", [
    ("[" * 100_000, "--values"),
    ('{"stuck": [' + ",".join(["1"] * 40_000) + "]}", "values.stuck"),
    ('{"effectiveness": [true]}', "values.effectiveness"),
    ('{"delay": [3.7]}', "values.delay"),
    ('{"bogus": [1]}', "values.bogus"),
    ('{"stuck": [1' + "0" * 400 + "]}", "values.stuck"),
])  # fmt: skip
def test_faults_grid_values_are_checked(tmp_path, values, key):
    t0 = time.perf_counter()
    r = _cli("hsv_env.faults_grid", "--values", values, "--out", str(tmp_path / "o"),
             cwd=tmp_path, timeout=60)  # fmt: skip
    _one_line_error(r, key)
    assert time.perf_counter() - t0 < 20 and not (tmp_path / "o").exists()


def test_plans_and_replays_are_bounded(tmp_path):
    from hsv_env import _core

    env = _core.Env({}, 0)
    t0 = time.perf_counter()
    with pytest.raises(InvalidInputError, match="resets"):
        env.set_rng_position(0, 10**7)
    assert time.perf_counter() - t0 < 3.0  # refused at once, not after a hang
    env.set_rng_position(0, 1000)
    assert env.rng_position() == (0, 1000)
    t0 = time.perf_counter()
    r = _cli("hsv_env.campaign", "--controllers", "tsmc", "--episodes", str(10**7), "--chunk", "1",
             "--batch", "1", "--backend", "local", "--out", str(tmp_path / "c"), cwd=tmp_path,
             timeout=120)  # fmt: skip
    _one_line_error(r, "chunk")
    assert time.perf_counter() - t0 < 60 and not (tmp_path / "c").exists()


# --------------------------------------------------------------------------- D. SB3 sections
@pytest.mark.parametrize("extra,key", [
    ({"ppo": {"bogus": 1}}, "ppo.bogus"),
    ({"ppo": {"seed": 3}}, "ppo.seed"),
    ({"ppo": {"device": "cuda"}}, "ppo.device"),
    ({"sac": {"policy_kwargs": {}}}, "sac.policy_kwargs"),
    ({"ppo": {"tensorboard_log": "x"}}, "ppo.tensorboard_log"),
    ({"vec_normalize": {"bogus": True}}, "vec_normalize.bogus"),
    ({"vec_normalize": {"clip_obs": "big"}}, "vec_normalize.clip_obs"),
    ({"ppo": {"learning_rate_schedule": "linear"}}, "learning_rate"),
    ({"ppo": {"n_epochs": 0}}, "ppo.n_epochs"),
    ({"ppo": {"gamma": 1 + 10**400}}, "ppo.gamma"),
    ({1: 2}, "1"),
    ({"bogus": 2}, "bogus"),
    ({1: 2, "bogus": 2}, "unknown key"),
    ({"ppo": {"n_steps": 10**9}}, "ppo.n_steps"),
    ({"policy": {"net_arch": [10**7, 10**7]}}, "policy.net_arch"),
    ({"sac": {"buffer_size": 10**12}}, "sac.buffer_size"),
])  # fmt: skip
def test_sb3_sections_are_checked_with_one_line_naming_the_key(extra, key):
    from hsv_env.train.config import TrainConfig

    with pytest.raises(ValueError) as e:
        TrainConfig.from_dict({"total_timesteps": 100, **extra})
    assert key in str(e.value) and len(str(e.value).splitlines()) == 1, e.value
    assert type(e.value) is ValueError or isinstance(e.value, InvalidInputError)


def test_shipped_sb3_sections_are_accepted():
    from hsv_env.train.config import TrainConfig

    cfg = TrainConfig.from_dict({"total_timesteps": 100, "algorithm": "sac",
                                 "sac": {"ent_coef": "auto", "train_freq": 1},
                                 "vec_normalize": {"norm_obs": True, "clip_obs": 10.0}})  # fmt: skip
    assert cfg.sac["ent_coef"] == "auto"


# --------------------------------------------------------------------------- E. error classes
def test_wrong_types_are_invalid_input_errors(tmp_path):
    import json

    from hsv_env.envs import HSVCentroidEnv
    from hsv_env.policies import load, vecnorm
    from hsv_env.sb3 import HSVVecEnv

    good = {"norm_obs": True, "norm_reward": True, "clip_obs": 10.0, "clip_reward": 10.0,
            "gamma": 0.99, "epsilon": 1e-8, "obs_rms": {"mean": [0.0], "var": [1.0], "count": 1.0},
            "ret_rms": {"mean": 0.0, "var": 1.0, "count": 1.0}}  # fmt: skip
    p = tmp_path / "v_vecnormalize.json"
    for bad in ({**good, "obs_rms": {"mean": {"a": 1}, "var": [1.0], "count": 1.0}},
                {**good, "clip_obs": 10**400},
                {**good, "ret_rms": {"mean": 0.0, "var": 1.0, "count": 10**400}}):  # fmt: skip
        p.write_text(json.dumps(bad))
        _quick(vecnorm.read, p)
    _quick(load, 123, match="policy")
    _quick(HSVCentroidEnv, delay_steps={5, 3}, match="delay_steps")
    env = HSVCentroidEnv()
    env.reset(seed=0)
    _quick(env.step, np.ma.masked_all(3), match="masked")
    vec = HSVVecEnv(num_envs=3)
    vec.reset()
    _quick(vec.step, np.ma.masked_all((3, 3)), match="masked")
    assert vec.get_attr("render_mode", indices=slice(0, 2)) == [None, None]
    _quick(vec.get_attr, "render_mode", indices=object(), match="indices")


@pytest.mark.parametrize("args,key", [
    (["--throughput", "--repeats", "0"], "--repeats"),
    (["--workers", "0"], "--workers"),
])  # fmt: skip
def test_campaign_counts_are_checked_before_ray(tmp_path, args, key):
    r = _cli("hsv_env.campaign", "--controllers", "tsmc", "--episodes", "8", "--out",
             str(tmp_path / "c"), *args, cwd=tmp_path, timeout=60)  # fmt: skip
    _one_line_error(r, key)
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("module,args", [
    ("hsv_env.bench", ["--suite", "public", "--controllers", "tsmc"]),
    ("hsv_env.campaign", ["--controllers", "tsmc", "--episodes", "100000", "--backend", "local",
                          "--no-progress"]),
    ("hsv_env.perf", []),
])  # fmt: skip
def test_ctrl_c_is_one_line_and_status_130(tmp_path, module, args):
    import signal

    if module == "hsv_env.bench":
        args = [*args, "--out", str(tmp_path / "o")]
    elif module == "hsv_env.campaign":
        args = [*args, "--out", str(tmp_path / "o")]
    p = subprocess.Popen([sys.executable, "-m", module, *args], cwd=tmp_path, text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    time.sleep(6)  # imports done, work under way
    p.send_signal(signal.SIGINT)
    t0 = time.perf_counter()
    _, err = p.communicate(timeout=30)
    assert time.perf_counter() - t0 < 5
    assert p.returncode == 130, err[-2000:]
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert "Traceback" not in err and lines[-1].endswith("interrupted"), err[-2000:]


def test_a_well_formed_but_false_chunk_is_redone(tmp_path, capsys):
    pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    from hsv_env import monte_carlo as cp

    small = dict(controllers="tsmc", episodes=8, severities="moderate", conditions="ideal", seed=5,
                 chunk=4, batch=4, backend="local", progress=False)  # fmt: skip
    out = tmp_path / "c"
    first = cp.run_campaign(**small, out=out)
    chunk = sorted((out / "chunks").glob("*.parquet"))[0]
    t = pq.read_table(chunk)
    forged = t.set_column(t.schema.get_field_index("rms"), "rms", [[0.0] * t.num_rows])
    pq.write_table(forged, chunk)  # same schema, rows, seeds: only the results are false
    with pytest.raises(InvalidInputError, match="digest"):
        cp.load_results(out)
    again = cp.run_campaign(**small, out=out)
    assert "digest" in capsys.readouterr().err
    assert again["timing"]["chunks_run"] == 1
    assert again["summary"] == first["summary"]


def test_silent_acceptances_are_errors(tmp_path):
    import json

    from hsv_env.evaluation import load_suite
    from hsv_env.inversion import action_config

    s = load_suite("ideal")
    s = {**s, "episodes": [s["episodes"][0], s["episodes"][0]]}
    (tmp_path / "dup.json").write_text(json.dumps(s))
    _quick(load_suite, tmp_path / "dup.json", match="twice")
    _quick(action_config, {"space": "nu", "nu_max": [10**400, 1.0, 1.0]}, match="nu_max")


@pytest.mark.parametrize("name", ["tsmc_rbf", "tsmc_smdo", "tsmc"])
@pytest.mark.parametrize("index", [3, 5, 8, 19, 21])
def test_a_nan_observation_leaves_the_controller_unchanged(name, index):
    from hsv_env import _core
    from hsv_env.envs import HSVCentroidEnv

    env = HSVCentroidEnv()
    obs, _ = env.reset(seed=1)
    c = _core.Controller(name, {}, "realistic")
    for _ in range(5):
        obs = env.step(c.act(obs))[0]
    before = pickle.dumps(c)
    bad = obs.copy()
    bad[index] = np.nan
    assert np.array_equal(c.act(bad), np.zeros(3))
    assert pickle.dumps(c) == before  # no filter, observer or integral took the NaN in


def test_setstate_refuses_a_core_of_other_keywords():
    from hsv_env.envs import HSVCentroidEnv

    a, b = HSVCentroidEnv(severity="mild"), HSVCentroidEnv(severity="severe")
    state = a.__getstate__()
    state["core"] = b._core
    with pytest.raises(InvalidInputError, match="configuration"):
        HSVCentroidEnv.__new__(HSVCentroidEnv).__setstate__(state)
    a.set_conditions({"altitude": [30000, 35000]})  # the condition set may change after init
    twin = pickle.loads(pickle.dumps(a))
    assert twin._core.conditions() == a._core.conditions()
