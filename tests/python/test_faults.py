"""Actuator faults and transport delay (docs/model.md §7.1, docs/benchmark.md §3.2) through the
Python API: HSVCentroidFaults-v0 passes both env checkers, its episodes replay from
``info["scenario"]``, the vector env equals single envs, bad values are rejected naming the key,
and HSVCentroid-v0's shipped suites replay value for value (no fault or delay is drawn from the
env generator)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import assert_same, random_actions
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import hsv_env
from hsv_env import _core
from hsv_env import evaluation as ev
from hsv_env.envs import HSVCentroidEnv
from hsv_env.errors import InvalidInputError

FAULTS = hsv_env.FAULTS_ENV_ID
FAULT_KEYS = ("kind", "surface", "onset", "effectiveness", "offset", "rate_factor")


def test_checkers_pass_on_the_faults_env_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(gym.make(FAULTS).unwrapped)
        sb3_check_env(gym.make(FAULTS))


def _close(count: int, total: int, p: float) -> bool:
    """``count / total`` within 4.5 binomial standard deviations of ``p``."""
    return abs(count / total - p) < 4.5 * (p * (1 - p) / total) ** 0.5


def test_the_faults_env_draws_the_documented_distribution():
    """docs/benchmark.md §3.2, version 4: kind 25 % each; surface uniform (stuck: an elevon);
    t_f U[1, 6] s, λ U[0.3, 0.8], Δ U[−3, 3]°, ρ U[0.2, 0.5]; delay uniform over 0…4 for every
    kind; severity mild, moderate or severe."""
    env = gym.make(FAULTS)
    n = 4000
    kinds, surfaces, delays, sev, lam = [], [], [], [], []
    for seed in range(n):
        _, info = env.reset(seed=seed)
        sc = info["scenario"]
        f = sc["fault"]
        assert set(f) == set(FAULT_KEYS)
        kinds.append(f["kind"])
        surfaces.append(f["surface"])
        delays.append(sc["delay"])
        sev.append(sc["severity"])
        if f["kind"] != "none":
            assert 1.0 <= f["onset"] <= 6.0
        if f["kind"] == "effectiveness":
            assert 0.3 <= f["effectiveness"] <= 0.8
            assert f["offset"] == 0.0 and f["rate_factor"] == 1.0
            lam.append(f["effectiveness"])
        elif f["kind"] == "stuck":
            assert -3.0 <= f["offset"] <= 3.0
            assert f["surface"] != "rudder"  # out of the distribution (docs/benchmark.md §3.2)
            assert f["effectiveness"] == 1.0 and f["rate_factor"] == 1.0
        elif f["kind"] == "rate_limit":
            assert 0.2 <= f["rate_factor"] <= 0.5
        assert info["fault"] == {"kind": f["kind"], "surface": f["surface"], "active": False}
    assert min(lam) < 0.35 and max(lam) > 0.75  # the whole of [0.3, 0.8] is drawn
    for k in _core.FAULT_KINDS:
        nk = kinds.count(k)
        assert _close(nk, n, 0.25), (k, nk)
        dk = [d for d, kk in zip(delays, kinds, strict=True) if kk == k]
        assert all(_close(dk.count(d), nk, 0.2) for d in range(5)), (
            k,
            [dk.count(d) for d in range(5)],
        )
        sk = [s for s, kk in zip(surfaces, kinds, strict=True) if kk == k]
        if k in ("effectiveness", "rate_limit"):
            assert all(_close(sk.count(s), nk, 1 / 3) for s in _core.SURFACES), (k, sk)
        elif k == "stuck":
            assert sk.count("rudder") == 0 and _close(sk.count("left_elevon"), nk, 0.5)
    assert all(_close(sev.count(s), n, 1 / 3) for s in ("mild", "moderate", "severe"))
    assert sev.count("nominal") == 0
    # an explicit stuck fault draws an elevon; a stuck rudder stays available as an option
    stuck = {env.reset(seed=s, options={"fault": {"kind": "stuck"}})[1]["scenario"]["fault"]["surface"]
             for s in range(60)}  # fmt: skip
    assert stuck == {"right_elevon", "left_elevon"}
    _, info = env.reset(seed=0, options={"fault": {"kind": "stuck", "surface": "rudder"}})
    assert info["scenario"]["fault"]["surface"] == "rudder"


def test_the_faults_suite_is_version_4_with_250_episodes_per_kind():
    """The packaged ``faults`` suite (docs/benchmark.md §3.3): version 4, 250 episodes of each
    kind drawn from HSVCentroidFaults-v0 (the generator rebuilds them), seeds disjoint from the
    other suites' and below the tuning split's."""
    from hsv_env import suites

    s = ev.load_suite("faults")
    assert s["version"] == 4 and suites.SUITES["faults"].version == 4
    assert ev.load_suite("public")["version"] == ev.load_suite("ideal")["version"] == 3
    assert s["env_id"] == FAULTS and s["group_key"] == "fault"
    assert s["groups"] == list(_core.FAULT_KINDS)
    eps = s["episodes"]
    assert len(eps) == 1000
    for k in _core.FAULT_KINDS:
        mine = [e for e in eps if e["fault"] == k]
        assert len(mine) == 250 and all(e["options"]["fault"]["kind"] == k for e in mine)
    assert {e["options"]["delay"] for e in eps} == {0, 1, 2, 3, 4}
    assert {e["options"]["fault"]["surface"] for e in eps if e["fault"] == "stuck"} == {
        "right_elevon", "left_elevon"}  # fmt: skip
    seeds = {e["seed"] for e in eps}
    assert len(seeds) == 1000 and max(seeds) < suites.TUNING_SEED_MIN
    others = {e["seed"] for n in ("public", "ideal") for e in ev.load_suite(n)["episodes"]}
    assert not seeds & others
    assert suites.build("faults", 2) == {**s, "episodes": [e for e in eps if int(e["id"][-3:]) < 2]}


def test_faults_episode_replays_bit_for_bit_and_the_fault_switches_on():
    env = gym.make(FAULTS)
    _, info = env.reset(seed=5, options={"fault": {"kind": "stuck", "onset": 0.5}})
    sc = info["scenario"]
    assert sc["fault"]["kind"] == "stuck" and sc["fault"]["onset"] == 0.5
    other = gym.make("HSVCentroid-v0")
    _, info2 = other.reset(seed=123, options=sc)
    assert info2["scenario"] == sc
    acts = random_actions(0, 120, (3,), 0.2)
    for k, a in enumerate(acts):
        o1, r1, t1, _, i1 = env.step(a)
        o2, r2, t2, _, i2 = other.step(a)
        assert_same(o1, o2)
        assert r1 == r2 and t1 == t2
        assert_same(i1["deflection"], i2["deflection"])
        assert i1["fault"] == i2["fault"]
        assert i1["fault"]["active"] == (k + 1 >= 50)
        if t1:
            break


def test_vector_env_equals_single_envs_with_faults():
    n, seed = 4, 11
    venv = gym.make_vec(FAULTS, num_envs=n)
    singles = [gym.make(FAULTS) for _ in range(n)]
    _, vinfo = venv.reset(seed=seed)
    for i, e in enumerate(singles):
        _, info = e.reset(seed=seed + i)
        assert_same(vinfo["scenario"][i], info["scenario"])
    assert any(vinfo["scenario"][i]["fault"]["kind"] != "none" for i in range(n))
    acts = random_actions(seed, 200, (n, 3), 0.2)
    pending = [False] * n  # NEXT_STEP: the vector env resets a finished sub-env on the next step
    for t in range(200):
        vobs, vrew, vterm, _, vinfo = venv.step(acts[t])
        for i, e in enumerate(singles):
            if pending[i]:
                obs, info = e.reset()
                pending[i] = False
                assert_same(vobs[i], obs)
                continue
            obs, rew, term, _, info = e.step(acts[t][i])
            assert_same(vobs[i], obs)
            assert vrew[i] == rew and vterm[i] == term
            assert_same(vinfo["deflection"][i], info["deflection"])
            assert vinfo["fault"]["active"][i] == info["fault"]["active"]
            assert vinfo["fault"]["kind"][i] == info["fault"]["kind"]
            pending[i] = term


def test_delay_holds_the_trim_command_then_plays_the_actions_late():
    env = HSVCentroidEnv(conditions="ideal")
    d = 3
    _, info = env.reset(seed=0, options={"delay": d, "reference": {"kind": "zero"}})
    trim = np.degrees(info["deflection"]).copy()
    step = np.array([0.0, 0.0, 0.25], np.float32)  # a 5° rudder step
    rud = []
    for _ in range(8):
        *_, info = env.step(step)
        rud.append(np.degrees(info["deflection"][2]))
    # steps 0 … d−1 fly the trim (the rudder stays at 0), the step reaches the rudder at step d
    assert rud[:d] == [trim[2]] * d
    assert rud[d] == pytest.approx(1.0)  # 100 °/s for 10 ms


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"fault": {"effectiveness": 1.5}}, "fault.effectiveness"),
        ({"fault": {"rate_factor": 0.0}}, "fault.rate_factor"),
        ({"fault": {"offset": 90.0}}, "fault.offset"),
        ({"fault": {"onset": -1.0}}, "fault.onset"),
        ({"fault": {"kind": "jammed"}}, "fault.kind"),
        ({"fault": {"surface": "canard"}}, "fault.surface"),
        ({"fault": {"kind": "stuck", "effectiveness": 0.5}}, "fault.effectiveness"),
        ({"fault": {"bogus": 1}}, "fault.bogus"),
        ({"delay": 11}, "delay"),
        ({"delay": 1.5}, "delay"),
    ],
)
def test_bad_fault_options_raise_naming_the_key_and_change_nothing(options, key):
    env = gym.make(FAULTS)
    _, info = env.reset(seed=1)
    before = env.unwrapped.scenario
    with pytest.raises(InvalidInputError, match=key.replace(".", r"\.")) as e:
        env.reset(options=options)
    assert "\n" not in str(e.value)
    assert env.unwrapped.scenario == before


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"fault_weights": {"stuck": -1.0}}, "fault_weights"),
        ({"fault_weights": {"jammed": 1.0}}, "fault_weights"),
        ({"delay_steps": (3, 1)}, "delay_steps"),
        ({"delay_steps": (0, 11)}, "delay_steps"),
        ({"delay_steps": (0.0, 1.0)}, "delay_steps"),
    ],
)
def test_bad_fault_arguments_raise_naming_the_key(kwargs, key):
    with pytest.raises(InvalidInputError, match=key):
        HSVCentroidEnv(**kwargs)


def test_keys_that_do_not_apply_are_accepted_at_their_defaults():
    env = HSVCentroidEnv()
    opts = {"fault": {"kind": "rate_limit", "surface": "rudder", "onset": 2.0, "effectiveness": 1.0,
                      "offset": 0.0, "rate_factor": 0.3}}  # fmt: skip
    _, info = env.reset(seed=0, options=opts)
    assert info["scenario"]["fault"] == opts["fault"]


@pytest.mark.parametrize("name", ["public", "ideal"])
def test_shipped_suites_replay_value_for_value(name):
    """HSVCentroid-v0 draws no fault and no delay: re-drawing a shipped suite's episodes from their
    seeds gives every shipped value, with the fault and delay at their defaults."""
    suite = ev.load_suite(name)
    envs = {}
    for e in suite["episodes"][::7]:
        key = (e["severity"], suite["conditions"])
        env = envs.setdefault(key, HSVCentroidEnv(severity=e["severity"], conditions=key[1]))
        _, info = env.reset(seed=e["seed"])
        got = dict(info["scenario"])
        assert got.pop("fault") == {"kind": "none", "surface": "right_elevon", "onset": 0.0,
                                    "effectiveness": 1.0, "offset": 0.0, "rate_factor": 1.0}  # fmt: skip
        assert got.pop("delay") == 0
        shipped = {k: v for k, v in e["options"].items() if k not in ("fault", "delay")}
        assert got == shipped, e["id"]


def test_feasibility_grid_sets_the_cell_and_counts_successes():
    from hsv_env import entries
    from hsv_env.analysis import fault_feasibility as fg
    from hsv_env.suites import TUNING_SEED_MIN

    grid = fg.cells(["stuck", "delay"], surfaces=["left_elevon"], conditions=[(42.0, 18.0)],
                    values={"stuck": [2.0], "delay": [3.0]})  # fmt: skip
    assert [(c.kind, c.surface, c.value) for c in grid] == [
        ("stuck", "left_elevon", 2.0),
        ("delay", "-", 3.0),
    ]
    eps = fg.episodes(grid, 2)
    assert all(e["seed"] >= TUNING_SEED_MIN for e in eps)
    for e in eps[:2]:
        o = e["options"]
        assert o["fault"]["kind"] == "stuck" and o["fault"]["offset"] == 2.0
        assert o["initial"]["altitude"] == 42_000.0
    assert eps[2]["options"]["fault"]["kind"] == "none" and eps[2]["options"]["delay"] == 3
    _, info = HSVCentroidEnv().reset(options=eps[0]["options"])
    assert abs(info["mach"] - 18.0) < 1e-9
    rows, results = fg.run_grid({"tsmc": entries.make("tsmc")}, grid, 2)
    assert [r["episodes"] for r in rows] == [2, 2]
    assert rows[0]["successes"] == sum(r.success for r in results["tsmc"][:2])
    assert "| left_elevon | 42 | 18 |" in fg.markdown(rows, ["tsmc"])
    # the fault cells cycle through the delays of the faults env; the delay rows keep theirs
    assert [e["options"]["delay"] for e in eps] == [fg.DELAYS[0], fg.DELAYS[1], 3, 3]
    assert rows[0]["by_delay"] == {
        d: [int(results["tsmc"][k].success), 1] for k, d in enumerate(fg.DELAYS[:2])
    }


def test_grid_tables_from_records_by_hand():
    """The summary, flyability and paired-success tables of the grid, on records made by hand:
    the counts, the 98 % mark and the paired difference (entry − reference)."""
    from hsv_env.analysis import fault_feasibility as fg

    def rec(cell, kind, surface, delay, ok_oracle, ok_tsmc):
        return {"cell": cell, "id": f"c{cell}-{delay}", "kind": kind, "surface": surface,
                "parameter": fg.PARAMETERS[kind][0], "value": 0.0, "altitude_km": 34.0,
                "mach": 14.5, "severity": "mild", "delay": delay,
                "success": {"oracle": ok_oracle, "tsmc": ok_tsmc},
                "reason": {"oracle": None if ok_oracle else "beta_out_of_range",
                           "tsmc": None if ok_tsmc else "alpha_out_of_range"},
                "rms_after_onset": {}}  # fmt: skip

    records = [rec(0, "stuck", "left_elevon", d, True, d == 0) for d in (0, 0, 1, 1)]
    records += [rec(1, "stuck", "rudder", 0, False, False)] * 2
    flyable = fg.flyability(records, ["oracle", "tsmc"])
    assert "| stuck | left_elevon | 0 | 2/2 | 2/2 | yes |" in flyable
    assert "| stuck | left_elevon | 1 | 2/2 | 0/2 | yes |" in flyable
    assert "| stuck | rudder | 0 | 0/2 | 0/2 | **no** |" in flyable
    assert "| stuck | left_elevon | offset = 0 | 4/4 | 2/4 |" in fg.summary(
        records, ["oracle", "tsmc"]
    )
    paired = fg.paired_success(records, ["oracle", "tsmc"], "oracle")
    assert "| stuck | left_elevon | 4 | -50.0 [" in paired
    assert "| stuck | rudder | 2 | +0.0 [+0.0, +0.0] |" in paired
    rows = fg.tally(records)
    assert [(r["entry"], r["successes"], r["episodes"]) for r in rows] == [
        ("oracle", 4, 4), ("tsmc", 2, 4), ("oracle", 0, 2), ("tsmc", 0, 2)
    ]  # fmt: skip
    assert rows[1]["by_delay"] == {0: [2, 2], 1: [0, 2]}


def test_grid_command_remakes_and_pastes_its_tables(tmp_path):
    """``faults_grid --from`` makes the tables of an earlier run again without flying, and
    ``--update-docs`` pastes them between the page's markers (the rest of the page kept)."""
    from hsv_env.cli import faults_grid

    run = tmp_path / "run"
    args = ["--kinds", "delay", "--values", '{"delay": [2]}', "--per-cell", "1",
            "--controllers", "tsmc", "--out", str(run)]  # fmt: skip
    assert faults_grid.main(args) == 0
    page = tmp_path / "faults.md"
    page.write_text("intro\n<!-- faults-grid:start -->\nold\n<!-- faults-grid:end -->\nmiddle\n"
                    "<!-- faults-grid-cells:start -->\n<!-- faults-grid-cells:end -->\nend\n")  # fmt: skip
    again = tmp_path / "again"
    assert (
        faults_grid.main(["--from", str(run), "--out", str(again), "--update-docs", str(page)]) == 0
    )
    assert (again / "grid.md").read_text() == (run / "grid.md").read_text()
    text = page.read_text()
    assert "old" not in text and text.startswith("intro\n") and text.endswith("end\n")
    assert "| none (delay alone) | - | 2 steps |" in text and "middle" in text
    assert "--per-cell 1" in text  # the command that flew it, not the --from call
    assert faults_grid.main(["--from", str(tmp_path / "nothing"), "--out", str(again)]) == 2


def test_rms_after_onset_per_axis_by_hand():
    """``rms_after_onset_p``, ``_q``, ``_r`` (docs/benchmark.md §3.2): the RMS of each axis's
    error over the steps from the onset on, beside the combined one, on a four-step episode."""
    e_deg = np.array([[1.0, 0.0, 0.0], [2.0, -1.0, 0.0], [0.0, 3.0, 4.0], [-2.0, 1.0, 0.0]])
    t = np.array([0.01, 0.02, 0.03, 0.04])
    acts = np.zeros((4, 3))
    m = ev.episode_metrics(np.radians(e_deg), acts, np.zeros(3), t, onset=0.02)
    # from t = 0.02 on: p 2, 0, −2; q −1, 3, 1; r 0, 4, 0
    assert m["rms_after_onset_p"] == pytest.approx(np.sqrt(8 / 3))
    assert m["rms_after_onset_q"] == pytest.approx(np.sqrt(11 / 3))
    assert m["rms_after_onset_r"] == pytest.approx(np.sqrt(16 / 3))
    assert m["rms_after_onset"] == pytest.approx(np.sqrt(35 / 3))
    assert m["rms_p"] == pytest.approx(np.sqrt(9 / 4))  # the whole episode
    assert {"rms_after_onset_p", "rms_after_onset_q", "rms_after_onset_r"} <= set(ev.METRICS)
    # no shift: the whole episode
    m0 = ev.episode_metrics(np.radians(e_deg), acts, np.zeros(3), t, onset=None)
    assert m0["rms_after_onset_q"] == pytest.approx(np.sqrt(11 / 4))


def test_episode_results_and_the_bench_name_the_fault_and_delay(tmp_path):
    """``EpisodeResult`` and the bench's ``episodes.csv`` carry ``fault_kind``, ``fault_surface``
    and ``delay``; the faults tables are per kind, surface and delay, paired on the episodes
    both entries fly, combined and per axis."""
    import csv
    import subprocess
    import sys

    from hsv_env import entries

    suite = ev.select(ev.load_suite("faults"), per_severity=1)
    eps = suite["episodes"]
    assert [e["fault"] for e in eps] == list(_core.FAULT_KINDS)
    res = ev.run_batched(entries.make("tsmc"), eps, steps=50)
    one = ev.run_episode(entries.make("tsmc"), eps[2], steps=50)
    assert one.fault_kind == res[2].fault_kind == "stuck"
    for e, r in zip(eps, res, strict=True):
        f = e["options"]["fault"]
        assert r.fault_kind == f["kind"] and r.delay == e["options"]["delay"]
        assert r.fault_surface == (f["surface"] if f["kind"] != "none" else "none")
    out = tmp_path / "b"
    r = subprocess.run([sys.executable, "-m", "hsv_env.bench", "--suite", "faults", "--episodes", "1",
                        "--controllers", "tsmc", "indi", "--out", str(out)],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    with (out / "episodes.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 8
    by_id = {e["id"]: e for e in eps}
    for row in rows:
        e = by_id[row["id"]]
        assert row["fault_kind"] == e["fault"] and int(row["delay"]) == e["options"]["delay"]
        for ax in "pqr":
            assert float(row[f"rms_after_onset_{ax}"]) >= 0.0
    paired = (out / "paired.md").read_text()
    for title in ("Per fault kind", "Per faulty surface", "Per transport delay"):
        assert f"**{title}" in paired
    assert "| pairs |" in paired and "Δ q [95 % CI]" in paired


def test_faults_success_block_by_hand():
    """The faults bench's success-first block (docs/faults.md): per kind with its Wilson
    interval, per delay in percent, the oracle marked as the floor."""
    from hsv_env.analysis import statistics as st
    from hsv_env.cli.bench import fault_success_markdown
    from hsv_env.evaluation import EpisodeResult

    def res(i, kind, delay, ok):
        return EpisodeResult(id=f"e{i}", severity="mild", success=ok, steps=1000,
                             termination_reason=None if ok else "beta_out_of_range", metrics={},
                             fault_kind=kind, fault_surface="left_elevon", delay=delay)  # fmt: skip

    tsmc = [res(0, "none", 0, True), res(1, "stuck", 0, False), res(2, "stuck", 2, True),
            res(3, "stuck", 2, True)]  # fmt: skip
    oracle = [res(k, r.fault_kind, r.delay, True) for k, r in enumerate(tsmc)]
    md = fault_success_markdown({"tsmc": tsmc, "oracle": oracle})
    lo, hi = st.wilson_ci(2, 3)
    assert (
        f"| TSMC | 100.0 [{100 * st.wilson_ci(1, 1)[0]:.1f}, 100.0] | {200 / 3:.1f} [{100 * lo:.1f}, {100 * hi:.1f}] |"
        in md
    )
    assert "| entry | 0 (0 ms) | 2 (20 ms) |" in md
    assert "| TSMC | 50.0 | 100.0 |" in md
    assert "| oracle (planner, privileged) (floor, not ranked) | 100.0 | 100.0 |" in md
