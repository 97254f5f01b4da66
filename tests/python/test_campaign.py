"""Monte-Carlo campaigns (hsv_env.monte_carlo, python -m hsv_env.campaign): determinism, Ray ≡ local, resume, faults, PPO cache.

One local Ray with 2 CPUs for the whole module; episodes are few (a sliding-mode episode is a few
ms on the batch).
"""

from __future__ import annotations

import json
import os
import signal
import threading
import time

import numpy as np
import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("pyarrow")

from hsv_env import entries  # noqa: E402
from hsv_env import evaluation as ev  # noqa: E402
from hsv_env import monte_carlo as cp  # noqa: E402
from hsv_env.analysis.figures import LABELS  # noqa: E402
from hsv_env.cli.campaign import main as campaign_main  # noqa: E402
from hsv_env.envs import HSVCentroidEnv  # noqa: E402
from hsv_env.errors import InvalidInputError  # noqa: E402

COND = "realistic"
BASE = dict(controllers="tsmc,tsmc_smdo", episodes=24, severities="moderate,severe",
            conditions=COND, seed=11, batch=4, progress=False)  # fmt: skip


def _same(a, b) -> bool:
    """Two result tables are equal row for row, bit for bit (NaN equal to NaN: a metric after
    the onset is NaN for an episode that ended before it)."""
    if a.schema != b.schema or a.num_rows != b.num_rows:
        return False
    for x, y in zip(a.to_pylist(), b.to_pylist(), strict=True):
        for k in x:
            u, v = x[k], y[k]
            if isinstance(u, float) and isinstance(v, float) and np.isnan(u) and np.isnan(v):
                continue
            if u != v:
                return False
    return True


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The reference: the campaign run in-process in one chunk."""
    out = tmp_path_factory.mktemp("clean")
    cp.run_campaign(**BASE, out=out, chunk=24, backend="local")
    return cp.load_results(out)


def test_episode_options_come_from_seed_and_index():
    spec = cp.CampaignSpec(("tsmc",), 10, ("mild", "severe"), COND, 7, batch=1)
    for i in (0, 3, 9):
        sev = ("mild", "severe")[i % 2]
        _, info = HSVCentroidEnv(severity=sev, conditions=COND).reset(seed=7 + i)
        assert cp.episode_options(spec, i) == info["scenario"]
        assert cp.episode_options(spec, i)["severity"] == sev
    # independent of what was drawn before
    assert cp.campaign_episodes(spec, 5, 7) == cp.campaign_episodes(spec, 0, 10)[5:7]


def test_ray_and_local_backends_identical_for_any_split(local_ray, clean, tmp_path):
    r = cp.run_campaign(**BASE, out=tmp_path / "ray", chunk=4, backend="ray")
    t = cp.load_results(tmp_path / "ray")
    assert t.num_rows == 48
    assert _same(t, clean)
    assert r["timing"]["chunks_run"] == 12
    assert len(r["timing"]["policy_loads"]) >= 1
    # a single chunk rerun alone gives the same rows
    spec = r["spec"]
    alone = cp.run_chunk(spec, "tsmc_smdo", 12, 16)["columns"]
    rows = [
        x for x in clean.to_pylist() if x["controller"] == "tsmc_smdo" and 12 <= x["episode"] < 16
    ]
    assert [dict(zip(alone, v, strict=True)) for v in zip(*alone.values(), strict=True)] == rows


def test_resume_skips_finished_chunks(tmp_path, clean):
    out = tmp_path / "c"
    cp.run_campaign(**BASE, out=out, chunk=8, backend="local")
    files = sorted((out / "chunks").glob("*.parquet"))
    assert len(files) == 6
    victim = files[2]
    victim.unlink()
    (out / "chunks" / f".{victim.name}.123.tmp").write_bytes(b"partial")  # an interrupted write
    mtimes = {f: f.stat().st_mtime_ns for f in files if f != victim}
    r = cp.run_campaign(**BASE, out=out, chunk=8, backend="local")
    assert r["timing"]["chunks_run"] == 1
    assert victim.exists()
    assert all(f.stat().st_mtime_ns == m for f, m in mtimes.items())
    assert _same(cp.load_results(out), clean)
    timing = json.loads((out / "timing.json").read_text())
    assert timing["chunks_run"] == 1 and timing["previous"][0]["chunks_run"] == 6
    again = cp.run_campaign(**BASE, out=out, chunk=8, backend="local")
    assert again["timing"]["chunks_run"] == 0
    # nothing left to fly: timing.json keeps the speed of the runs that flew the chunks
    assert json.loads((out / "timing.json").read_text()) == timing


def test_resume_rejects_another_campaign(tmp_path):
    out = tmp_path / "c"
    cp.run_campaign(**{**BASE, "episodes": 4}, out=out, chunk=4, backend="local")
    before = sorted(p.name for p in (out / "chunks").iterdir())
    with pytest.raises(InvalidInputError, match="seed"):
        cp.run_campaign(**{**BASE, "episodes": 4, "seed": 12}, out=out, chunk=4, backend="local")
    with pytest.raises(InvalidInputError, match="batch"):
        cp.run_campaign(**{**BASE, "episodes": 4, "batch": 2}, out=out, chunk=4, backend="local")
    assert sorted(p.name for p in (out / "chunks").iterdir()) == before


@pytest.mark.parametrize(
    ("kwargs", "arg"),
    [({"controllers": "tsmc,bogus"}, "controllers"), ({"severities": "harsh"}, "severity"),
     ({"severities": "all,mild"}, "severity"), ({"conditions": "lunar"}, "conditions"),
     ({"chunk": 0}, "chunk"), ({"chunk": 6}, "chunk"), ({"batch": 0}, "batch"),
     ({"episodes": -1}, "episodes"), ({"backend": "dask"}, "backend")],
)  # fmt: skip
def test_bad_input_is_rejected_and_writes_nothing(tmp_path, kwargs, arg):
    args = {**BASE, "out": tmp_path / "x", "backend": "local", **kwargs}
    with pytest.raises(InvalidInputError, match=arg):
        cp.run_campaign(**args)
    assert not (tmp_path / "x").exists()


def test_worker_killed_mid_campaign_is_retried(local_ray, clean, tmp_path):
    out, hook = tmp_path / "c", tmp_path / "hook"
    hook.mkdir()
    target = cp.chunk_name("tsmc_smdo", 8, 16)
    box: dict = {}

    def go():
        try:
            box["r"] = cp.run_campaign(
                **BASE, out=out, chunk=8, backend="ray", _fault=(str(hook), target)
            )
        except BaseException as e:  # noqa: BLE001 - reported by the main thread
            box["error"] = e

    th = threading.Thread(target=go)
    th.start()
    marker = hook / f"{target}.pid"
    deadline = time.monotonic() + 60
    while not marker.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert marker.exists(), "the chunk never started"
    pid = int(marker.read_text())
    assert pid != os.getpid()
    os.kill(pid, signal.SIGKILL)  # the worker dies in the middle of its chunk
    th.join(120)
    assert not th.is_alive()
    assert "error" not in box, box.get("error")
    with pytest.raises(ProcessLookupError):  # that worker is gone; Ray retried its chunk
        for _ in range(100):
            os.kill(pid, 0)
            time.sleep(0.05)
    assert (out / "chunks" / f"{target}.parquet").exists()
    t = cp.load_results(out)
    keys = list(zip(t["controller"].to_pylist(), t["episode"].to_pylist(), strict=True))
    assert len(keys) == len(set(keys)) == 48  # every episode exactly once
    assert _same(t, clean)


def test_policy_built_once_per_worker(local_ray, tmp_path):
    r = cp.run_campaign(controllers="ppo,tsmc", episodes=8, severities="severe", conditions=COND,
                        seed=3, out=tmp_path / "p", chunk=2, batch=2, backend="ray", progress=False)  # fmt: skip
    loads = r["timing"]["policy_loads"]
    assert r["timing"]["chunks_run"] == 8
    assert len(loads) <= 2  # two CPUs: at most two worker processes ran the chunks
    for per_worker in loads.values():
        assert all(n == 1 for n in per_worker.values())  # one load per worker, however many chunks
    t = cp.load_results(tmp_path / "p")
    assert sorted(set(t["controller"].to_pylist())) == ["ppo", "tsmc"]
    assert t.num_rows == 16
    # torch rounds by batch size: batches fixed by the episode index keep any split bit-identical
    cp.run_campaign(controllers="ppo,tsmc", episodes=8, severities="severe", conditions=COND, seed=3,
                    out=tmp_path / "q", chunk=8, batch=2, backend="local", progress=False)  # fmt: skip
    assert _same(cp.load_results(tmp_path / "q"), t)


def test_local_cache_builds_a_controller_once():
    spec = cp.CampaignSpec(("tsmc_rbf",), 6, ("mild",), COND, 0, 3, batch=3)
    cp.run_chunk(spec, "tsmc_rbf", 0, 3)
    cp.run_chunk(spec, "tsmc_rbf", 3, 6)
    assert cp.policy_loads()["tsmc_rbf"] == 1


def test_tables_and_worst_cases_replay(clean, tmp_path):
    out = tmp_path / "c"
    r = cp.run_campaign(**BASE, out=out, chunk=12, backend="local", worst=3)
    assert r["spec"].batch == 4
    rows = r["summary"]
    assert {(x["controller"], x["severity"]) for x in rows} == {
        (c, s) for c in ("TSMC", "TSMC+SMDO") for s in ("moderate", "severe")
    }
    for x in rows:
        assert x["episodes"] == 12
        sub = [e for e in clean.to_pylist() if LABELS[e["controller"]] == x["controller"]
               and e["severity"] == x["severity"]]  # fmt: skip
        assert x["rms_mean"] == pytest.approx(np.mean([e["rms"] for e in sub]), rel=1e-12)
        assert x["success_rate"] == np.mean([e["success"] for e in sub])
        assert x["rms_mean_ci_low"] <= x["rms_mean"] <= x["rms_mean_ci_high"]
        assert x["rms_iqm_ci_low"] <= x["rms_iqm"] <= x["rms_iqm_ci_high"]
        assert x["rms_p95"] == pytest.approx(np.percentile([e["rms"] for e in sub], 95), rel=1e-12)
    assert (out / "summary.md").read_text().count("| TSMC |") == 2
    cases = r["worst_cases"]
    assert len(cases) == 6
    smdo = [c for c in cases if c["controller"] == "tsmc_smdo"]
    m = cp.WORST_METRIC
    allr = sorted((e[m] for e in clean.to_pylist() if e["controller"] == "tsmc_smdo"), reverse=True)
    if all(e["success"] for e in clean.to_pylist()):
        assert [c[m] for c in smdo] == allr[:3]
    assert json.loads((out / "worst_cases.json").read_text()) == json.loads(json.dumps(cases))
    for c in smdo[:1] + cases[:1]:
        res = cp.replay(out, c["controller"], c["episode"])
        assert res.metrics["rms"] == c["rms"]
        env = HSVCentroidEnv(conditions=COND)
        _, info = env.reset(options=c["options"])
        assert info["scenario"] == c["options"]


def test_cli_writes_tables(tmp_path, capsys):
    out = tmp_path / "cli"
    assert campaign_main(["--controllers", "tsmc", "--episodes", "4", "--severity", "mild", "severe",
                    "--conditions", COND, "--seed", "2", "--out", str(out), "--chunk", "3", "--batch", "1",
                    "--backend", "local", "--no-progress"]) == 0  # fmt: skip
    for name in ("campaign.json", "summary.md", "summary.csv", "summary.json", "worst_cases.json",
                 "worst_cases.md", "timing.json"):  # fmt: skip
        assert (out / name).exists(), name
    assert len(list((out / "chunks").glob("*.parquet"))) == 2
    assert "**severe**" in capsys.readouterr().out
    # a user error: one line on stderr and status 2 (hsv_env.cli._common), nothing written
    assert campaign_main(["--controllers", "tsmc", "--episodes", "0", "--out", str(tmp_path / "bad"),
                          "--backend", "local", "--conditions", COND]) == 2  # fmt: skip
    assert not (tmp_path / "bad").exists()


def test_realistic_conditions_reach_the_episodes(tmp_path):
    spec = cp.CampaignSpec(("tsmc",), 4, ("moderate",), "realistic", 0, 4, batch=2)
    opts = [cp.episode_options(spec, i) for i in range(4)]
    _, info = HSVCentroidEnv(severity="moderate", conditions="realistic").reset(seed=2)
    assert opts[2] == info["scenario"]
    assert all(o["conditions"] == "realistic" for o in opts)
    assert len({o["initial"]["altitude"] for o in opts}) == 4  # the corridor is dispersed
    ideal = cp.CampaignSpec(("tsmc",), 4, ("moderate",), "ideal", 0, 4, batch=2)
    assert {cp.episode_options(ideal, i)["initial"]["altitude"] for i in range(4)} == {33000.0}
    r = cp.run_campaign("tsmc", 4, "moderate", "realistic", 0, tmp_path / "r", chunk=2,
                        backend="local", batch=2, progress=False)  # fmt: skip
    assert r["summary"][0]["episodes"] == 4


def test_cli_joins_a_running_cluster(local_ray, clean, tmp_path):
    """`--address` makes the command a driver of an existing Ray cluster (here the module's)."""
    import subprocess
    import sys

    address = ray.get_runtime_context().gcs_address
    out = tmp_path / "joined"
    args = [sys.executable, "-m", "hsv_env.campaign", "--controllers", "tsmc,tsmc_smdo",
            "--episodes", "24", "--severity", "moderate,severe", "--conditions", COND, "--seed", "11",
            "--out", str(out), "--chunk", "12", "--batch", "4", "--address", address, "--no-progress"]  # fmt: skip
    r = subprocess.run(args, capture_output=True, text=True, timeout=300, env={**os.environ})
    assert r.returncode == 0, r.stderr[-2000:]
    assert _same(cp.load_results(out), clean)
    timing = json.loads((out / "timing.json").read_text())
    assert timing["address"] == address and timing["cluster_cpus"] == 2


def test_own_policy_is_labelled_with_its_path(tmp_path):
    """``--policy PATH`` flies as the entry ``policy`` labelled with PATH, never as PPO."""
    import dataclasses

    import pyarrow as pa

    spec = cp.CampaignSpec(("ppo", "tsmc", cp.POLICY_ENTRY), 4, ("mild",), COND, 0, 4,
                           policy="/runs/mine", batch=4)  # fmt: skip
    labels = cp.entry_labels(spec)
    assert labels[cp.POLICY_ENTRY] == "/runs/mine"
    assert labels["ppo"] == LABELS["ppo"] and labels["tsmc"] == LABELS["tsmc"]
    plain = dataclasses.replace(spec, controllers=("ppo", "tsmc"), policy=None)
    assert cp.POLICY_ENTRY not in cp.entry_labels(plain)
    with pytest.raises(cp.InvalidInputError, match="controllers"):  # a policy needs its entry
        cp.CampaignSpec(("ppo",), 4, ("mild",), COND, 0, 4, policy="/runs/mine", batch=4)
    with pytest.raises(cp.InvalidInputError, match="controllers"):  # the entry needs a policy
        cp.CampaignSpec((cp.POLICY_ENTRY,), 4, ("mild",), COND, 0, 4, batch=4)
    cp.run_campaign(controllers="tsmc", episodes=4, severities="mild", conditions=COND, seed=0,
                    out=tmp_path / "c", chunk=4, batch=4, backend="local", progress=False)  # fmt: skip
    t = cp.load_results(tmp_path / "c")
    t = t.set_column(t.schema.get_field_index("controller"), "controller",
                     pa.array([cp.POLICY_ENTRY] * t.num_rows))  # fmt: skip
    assert {r["controller"] for r in cp.aggregate(t, ["mild"], labels)} == {"/runs/mine"}
    md = cp.worst_markdown(cp.worst_cases(t, 2), labels=labels)
    assert "| /runs/mine |" in md and f"| {LABELS['ppo']} |" not in md


def test_own_policy_flies_beside_the_shipped_ppo(tmp_path):
    """A campaign with ``--policy`` flies the shipped ``ppo`` and the policy side by side, on the
    same episodes, each under its own label; the ``ppo`` rows are the shipped policy's."""
    pytest.importorskip("torch")
    kw = dict(episodes=4, severities="mild", conditions=COND, seed=3, chunk=4, batch=4,
              backend="local", progress=False)  # fmt: skip
    own = cp.run_campaign(controllers="ppo", out=tmp_path / "own", policy="ppo_residual", **kw)
    assert own["spec"].controllers == ("ppo", cp.POLICY_ENTRY)
    assert json.loads((tmp_path / "own" / "campaign.json").read_text())["policy"] == "ppo_residual"
    assert {r["controller"] for r in own["summary"]} == {LABELS["ppo"], "ppo_residual"}
    t = cp.load_results(tmp_path / "own")
    rows = {c: [r for r in _rows(t) if r["controller"] == c] for c in ("ppo", cp.POLICY_ENTRY)}
    assert [r["episode"] for r in rows["ppo"]] == [r["episode"] for r in rows[cp.POLICY_ENTRY]]
    assert [r["rms"] for r in rows["ppo"]] != [r["rms"] for r in rows[cp.POLICY_ENTRY]]
    cp.run_campaign(controllers="ppo", out=tmp_path / "shipped", **kw)
    shipped = cp.load_results(tmp_path / "shipped")
    assert [r["rms"] for r in _rows(shipped)] == [r["rms"] for r in rows["ppo"]]
    summary = (tmp_path / "own" / "summary.md").read_text()
    assert "ppo_residual" in summary and LABELS["ppo"] in summary


def _rows(table):
    d = table.to_pydict()
    return [{k: d[k][i] for k in d} for i in range(table.num_rows)]


def test_faults_env_campaign_records_each_episodes_fault(tmp_path):
    out = tmp_path / "f"
    cp.run_campaign(["tsmc"], 8, "all", "realistic", 3, out, chunk=4, batch=4, backend="local",
                    progress=False, env_id="HSVCentroidFaults-v0")  # fmt: skip
    rows = cp.load_results(out).to_pylist()
    assert {r["severity"] for r in rows} <= {"mild", "moderate", "severe"}  # the faults env's
    for r in rows:
        f = ev.fault_fields(json.loads(r["options"]))
        assert (r["fault_kind"], r["fault_surface"], r["delay"]) == tuple(f.values())
    assert {r["fault_kind"] for r in rows} - {"none"}  # faults are drawn
    assert json.loads((out / "campaign.json").read_text())["env_id"] == "HSVCentroidFaults-v0"


def test_suite_campaign_flies_the_suites_episodes(tmp_path):
    out = tmp_path / "s"
    cp.run_campaign(["tsmc"], 8, out=out, chunk=8, batch=8, backend="local", progress=False,
                    suite="faults")  # fmt: skip
    rows = cp.load_results(out).to_pylist()
    suite = ev.load_suite("faults")
    direct = ev.run_suite(entries.make("tsmc"), {**suite, "episodes": suite["episodes"][:8]})
    for r, d, ep in zip(rows, direct, suite["episodes"][:8], strict=True):
        assert json.loads(r["options"]) == ep["options"] and r["severity"] == ep["severity"]
        assert r["rms_after_onset"] == d.metrics["rms_after_onset"] and r["success"] == d.success
        assert r["fault_kind"] == d.fault_kind and r["delay"] == d.delay
    with pytest.raises(InvalidInputError, match="has 1000 episodes"):
        cp.run_campaign(["tsmc"], 1001, out=tmp_path / "x", backend="local", suite="faults")
