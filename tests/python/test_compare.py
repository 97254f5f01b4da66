"""One call to score and compare (hsv_env.evaluation.compare), its policy specs and the tables'
formatter without columns."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hsv_env import _core, controllers, entries
from hsv_env import evaluation as ev
from hsv_env.analysis import statistics as st
from hsv_env.errors import InvalidInputError

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))
from rate_damper import RateDamper  # noqa: E402


def test_compare_public_is_the_bench_paired_table() -> None:
    cmp = ev.compare(RateDamper(), "public", label="mine", episodes=3, others=["tsmc_smdo"])
    assert [t[0] for t in cmp.tables] == ["severity"]
    assert cmp.floor == entries.ORACLE  # read from its results file: these episodes are in it
    assert set(cmp.results) == {"mine", "tsmc_smdo", "tsmc", entries.ORACLE}
    for sev in ev.SEVERITIES:
        mine, ref = cmp.row("mine", sev), cmp.row("TSMC", sev)
        assert ref["verdict"] == "reference" and mine["verdict"] in ("better", "worse", "tie")
        x = {r.id: r.metrics["rms_after_onset"] for r in cmp.results["mine"] if r.severity == sev}
        y = {r.id: r.metrics["rms_after_onset"] for r in cmp.results["tsmc"] if r.severity == sev}
        assert mine["diff"] == pytest.approx(np.mean([x[i] - y[i] for i in x]), rel=1e-12)
        o = {r.id: r.metrics["rms_after_onset"] for r in cmp.results["oracle"] if r.severity == sev}
        assert mine["excess"] == pytest.approx(np.mean([x[i] - o[i] for i in x]), rel=1e-12)
        assert mine["success_rate"] == 1.0  # the 20-line law flies
    text = str(cmp)
    assert "| mine |" in text and "| TSMC (reference) |" in text and "excess over oracle" in text
    # the same rows through the one formatter, without columns
    assert st.markdown(cmp.rows) == st.paired_markdown(cmp.rows, ev.SEVERITIES).replace(
        "paired episodes; rms_after_onset in °/s; reference TSMC)", "episodes)"
    )


def test_compare_faults_groups_by_kind_surface_and_delay() -> None:
    cmp = ev.compare(controllers.make("tsmc_smdo"), "faults", label="smdo", episodes=2)
    assert [t[0] for t in cmp.tables] == ["fault", "surface", "delay"]
    suite = ev.select(ev.load_suite("faults"), per_severity=2)
    by_id = {e["id"]: e["options"] for e in suite["episodes"]}
    for r in cmp.results["smdo"]:  # every result names its episode's fault and delay
        f = by_id[r.id].get("fault", {})
        assert r.fault_kind == f.get("kind", "none")
        assert r.fault_surface == (f["surface"] if r.fault_kind != "none" else "none")
        assert r.delay == by_id[r.id].get("delay", 0)
    kinds = {r["fault"] for r in cmp.table("fault")}
    assert kinds == set(_core.FAULT_KINDS)
    assert {r["surface"] for r in cmp.table("surface")} <= set(_core.SURFACES)
    row = cmp.row("smdo", "stuck", "fault")
    n = sum(1 for r in cmp.results["smdo"] if r.fault_kind == "stuck")
    assert row["trials"] == n and "pairs" in row
    assert "**Per faulty surface" in str(cmp) and "Δ q [95 % CI]" in str(cmp)


def test_compare_errors_name_the_argument() -> None:
    with pytest.raises(InvalidInputError, match="reference"):
        ev.compare(RateDamper(), "public", reference="nope", episodes=1)
    with pytest.raises(InvalidInputError, match="label"):
        ev.compare("tsmc", "public", episodes=1)  # the reference itself
    with pytest.raises(InvalidInputError, match="episodes"):
        ev.compare(RateDamper(), "public", episodes=0)


def test_resolve_module_callable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "my_law.py").write_text(
        "import numpy as np\n"
        "class Hold:\n    def __call__(self, obs):\n        return np.zeros(3)\n"
        "policy = Hold()\n"
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    assert entries.is_import_spec("my_law:policy") and not entries.is_import_spec("runs/mine")
    assert type(entries.resolve("my_law:Hold")).__name__ == "Hold"  # a class: its instance
    assert callable(entries.resolve("my_law:policy"))
    with pytest.raises(InvalidInputError, match="has no 'nothing'"):
        entries.resolve("my_law:nothing")
    with pytest.raises(InvalidInputError, match="cannot import"):
        entries.resolve("no_such_module_here:policy")


def test_bench_policy_module_callable(tmp_path: Path) -> None:
    (tmp_path / "mine.py").write_text(
        f"import sys\nsys.path.insert(0, {str(ROOT / 'examples')!r})\n"
        "from rate_damper import RateDamper\npolicy = RateDamper()\n"
    )
    r = subprocess.run(
        [sys.executable, "-m", "hsv_env.bench", "--controllers", "tsmc", "--policy",
         "mine:policy", "--episodes", "1", "--out", str(tmp_path / "out")],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "| mine:policy | 100.0" in r.stdout


def test_markdown_without_columns() -> None:
    res = ev.run_suite(RateDamper(), ev.select(ev.load_suite("public"), per_severity=1))
    rows = ev.summarize(res, "mine")
    assert st.markdown(rows) == st.markdown(rows, ev.SUMMARY_COLUMNS)
    assert st.markdown([{"a": 1, "b": "x"}]) == "| a | b |\n|---|---|\n| 1 | x |\n"
    with pytest.raises(ValueError, match="no rows"):
        st.markdown([])


def test_the_readme_comparison_runs(monkeypatch: pytest.MonkeyPatch, capsys) -> None:  # type: ignore[no-untyped-def]
    """The README's "Comparing a controller of your own" block runs as written (on 2 episodes
    per group here) and prints the paired tables of public and faults."""
    import functools
    import re

    text = (ROOT / "README.md").read_text()
    block = next(
        b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "class RateDamper" in b
    )
    assert len(block.split("class RateDamper")[1].split("\n\n\n")[0].splitlines()) <= 20
    monkeypatch.setattr(ev, "compare", functools.partial(ev.compare, episodes=2))
    exec(compile(block, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "| RateDamper |" in out and "**Per fault kind**" in out and "reference TSMC" in out
