"""The oracle's results files (docs/benchmark.md §4, ``python -m hsv_env.oracle``): every shipped
suite has one, made under this physics, and re-flying some of its episodes gives the recorded
figures exactly; a changed episode or physics version is never read."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hsv_env import _core, controllers, oracle_results, suites
from hsv_env import evaluation as ev
from hsv_env.cli import oracle as oracle_cli


@pytest.mark.parametrize("name", suites.ORACLE_SUITES)
def test_results_file_covers_the_suite_and_refly_matches(name: str) -> None:
    suite = ev.load_suite(name)
    doc = oracle_results.read(oracle_results.path_of(name))
    assert doc["physics_version"] == _core.PHYSICS_VERSION
    assert doc["suite_sha256"] == oracle_results.suite_digest(suite)
    assert doc["command"].startswith("python -m hsv_env.oracle")
    # the settings that act on these episodes are today's (a fault-only setting changed since
    # cannot touch a suite without faults; the flights below check it)
    acting = oracle_results.acting_settings
    assert acting(doc["planner"], suite) == acting(controllers.Oracle().settings(), suite)
    loaded = oracle_results.load(suite)
    assert loaded is not None and len(loaded) == len(suite["episodes"])
    # two episodes per group (the first and the last), flown again
    key = suite.get("group_key", "severity")
    picks = []
    for g in suite["groups"]:
        group = [i for i, e in enumerate(suite["episodes"]) if e[key] == g]
        picks += [group[0], group[-1]]
    part = {**suite, "episodes": [suite["episodes"][i] for i in picks]}
    again = ev.run_suite(controllers.make("oracle"), part)
    for i, r in zip(picks, again, strict=True):
        rec = loaded[i]
        assert (r.id, r.success, r.steps) == (rec.id, rec.success, rec.steps)
        # the flight is the project's arithmetic (the same bits on every CPU); the metrics are
        # numpy reductions, whose summation order may follow the CPU's SIMD width: to 1e-12
        assert r.metrics == pytest.approx(rec.metrics, rel=1e-12, abs=1e-15), r.id


def test_a_changed_episode_or_physics_is_flown_again(tmp_path: Path) -> None:
    suite = ev.select(ev.load_suite("public"), severities=["severe"], per_severity=2)
    suite = {**suite, "name": "probe"}
    out = tmp_path / "oracle_probe.json"
    doc = oracle_results.make(suite, out, "python -m hsv_env.oracle --local", local=True)
    assert oracle_results.load(suite, tmp_path) is not None
    changed = json.loads(json.dumps(suite))
    changed["episodes"][1]["options"]["delay"] = 3
    assert oracle_results.load(changed, tmp_path) is None
    stale = dict(doc, physics_version=_core.PHYSICS_VERSION - 1)
    out.write_text(json.dumps(stale))
    assert oracle_results.load(suite, tmp_path) is None
    assert oracle_results.load({**suite, "name": "absent"}, tmp_path) is None


def test_command_writes_a_results_file_the_bench_reads(tmp_path: Path) -> None:
    suite = ev.select(ev.load_suite("ideal"), severities=["mild"], per_severity=2)
    path = tmp_path / "probe.json"
    path.write_text(json.dumps({**suite, "name": "probe"}))
    out = tmp_path / "oracle_probe.json"
    assert oracle_cli.main(["--suite", str(path), "--out", str(out), "--local"]) == 0
    doc = oracle_results.read(out)
    assert [r["id"] for r in doc["episodes"]] == [e["id"] for e in suite["episodes"]]
    assert oracle_cli.main(["--suite", str(path), "--workers", "0"]) == 2


def test_tuning_episodes_are_tuning_seeds_of_one_kind() -> None:
    """The planner's tuning episodes: HSVCentroidFaults-v0 with the kind asked for, on seeds at
    or above the tuning split's, none of them a shipped suite's."""
    suite = oracle_results.tuning_suite("stuck", 3)
    assert [e["fault"] for e in suite["episodes"]] == ["stuck"] * 3
    assert all(e["options"]["fault"]["kind"] == "stuck" for e in suite["episodes"])
    assert min(e["seed"] for e in suite["episodes"]) >= suites.TUNING_SEED_MIN
    shipped = {e["seed"] for n in suites.SHIPPED for e in ev.load_suite(n)["episodes"]}
    assert not shipped & {e["seed"] for e in suite["episodes"]}


def test_tune_compares_settings_on_the_same_episodes(capsys: pytest.CaptureFixture[str]) -> None:
    """``python -m hsv_env.oracle --tune``: one row per variant, counted on the same episodes;
    a bad setting is one line and exit 2, before anything flies."""
    suite = oracle_results.tuning_suite("rate_limit", 1)
    rows = oracle_results.compare_settings(suite, [{}, {"iterations": 1}])
    assert [r["episodes"] for r in rows] == [1, 1]
    assert rows[0]["settings"] == {} and rows[1]["settings"] == {"iterations": 1}
    direct = ev.run_suite(controllers.Oracle(iterations=1), suite)
    assert rows[1]["successes"] == sum(r.success for r in direct)
    assert oracle_cli.main(["--tune", "rate_limit", "--episodes", "1", "--settings", "{}"]) == 0
    out = capsys.readouterr().out
    assert "| `{}` | " in out and "tuning episodes with fault kind rate_limit" in out
    assert oracle_cli.main(["--tune", "stuck", "--settings", "{}", '{"blocks": 3}']) == 2
    assert oracle_cli.main(["--tune", "sideways", "--episodes", "1"]) == 2
    assert "sideways" in capsys.readouterr().err
