"""The contract tables (the observation layout and the option lists) are generated from the
core's contract (``hsv_env._core``) into the docs' env page and the attitude page only (the README
links to the env page); this test fails when they differ. Regenerate with
``HSV_UPDATE_README=1 pytest tests/python/test_readme_contract.py``."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import pytest

from hsv_env.config import condition_fields_table, env_options_table
from hsv_env.observation import ATTITUDE_OBSERVATION_LAYOUT, layout_table
from hsv_env.options import ATTITUDE_RESET_OPTIONS, reset_options_table

ROOT = Path(__file__).resolve().parents[2]
#: The document of the rate task's contract tables (:data:`SECTIONS`); the attitude task's
#: page carries its own (in :data:`EXTRA_SECTIONS`).
RATE_DOCUMENTS = (ROOT / "docs" / "env.md",)
DOCUMENTS = (*RATE_DOCUMENTS, ROOT / "docs" / "attitude.md")
SECTIONS = {
    "observation-layout": layout_table,
}
#: Tables that only some documents carry: name -> (make, documents).
EXTRA_SECTIONS = {
    "reset-options": (reset_options_table, (ROOT / "docs" / "env.md",)),
    "env-options": (env_options_table, (ROOT / "docs" / "env.md",)),
    "condition-fields": (condition_fields_table, (ROOT / "docs" / "env.md",)),
    "attitude-observation-layout": (
        lambda: layout_table(ATTITUDE_OBSERVATION_LAYOUT),
        (ROOT / "docs" / "attitude.md",),
    ),
    "attitude-reset-options": (
        lambda: reset_options_table(ATTITUDE_RESET_OPTIONS),
        (ROOT / "docs" / "attitude.md",),
    ),
}


def _block(name: str) -> re.Pattern[str]:
    return re.compile(
        rf"(<!-- generated:{name} [^\n]*-->\n)(.*?)(<!-- end generated -->)", re.DOTALL
    )


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_readme_tables_are_generated_from_the_core(document: Path):
    text = document.read_text()
    updated = text
    sections = dict(SECTIONS) if document in RATE_DOCUMENTS else {}
    sections.update({n: m for n, (m, docs) in EXTRA_SECTIONS.items() if document in docs})
    for name, make in sections.items():
        pattern = _block(name)
        assert pattern.search(updated), f"{document.name} lacks the generated block {name!r}"
        updated = pattern.sub(lambda m, make=make: m.group(1) + make() + m.group(3), updated)
    if os.environ.get("HSV_UPDATE_README") == "1":
        document.write_text(updated)
        pytest.skip(f"{document.name} regenerated")
    assert updated == text, (
        f"{document.name}'s generated tables differ from hsv_env._core; regenerate"
    )


def test_the_readme_links_to_the_contract_instead_of_copying_it():
    """Docs once: no generated table in the README, and its contract section links to the env
    page, whose section it names exists."""
    readme = (ROOT / "README.md").read_text()
    assert "<!-- generated:" not in readme
    assert "| observation |" not in readme and "| index | group |" not in readme
    assert "(docs/env.md#the-contract)" in readme
    assert "\n## The contract\n" in (ROOT / "docs" / "env.md").read_text()


def test_tables_cover_the_whole_contract():
    import hsv_env._core as core

    obs = layout_table()
    for g in core.OBSERVATION_LAYOUT:
        assert f"`{g['name']}`" in obs
    # the groups tile 0..OBS_DIM_PRIVILEGED exactly once
    idx = [i for g in core.OBSERVATION_LAYOUT for i in range(g["start"], g["stop"])]
    assert idx == list(range(core.OBS_DIM_PRIVILEGED))
    env = env_options_table()
    for name in core.ENV_DEFAULTS:
        assert f"`{name}`" in env
    fields = condition_fields_table()
    for key in core.CONDITION_FIELDS:
        assert f"`{key}`" in fields
    reset = reset_options_table()
    for section, keys in core.RESET_OPTIONS.items():
        for key in keys:
            assert (f'["{section}"]["{key}"]' if section else f'["{key}"]') in reset


def _bench_block(text: str, name: str) -> str:
    m = re.search(rf"<!-- {name}:start -->\n(.*?)\n<!-- {name}:end -->", text, re.DOTALL)
    assert m, f"the {name} markers are missing"
    return m.group(1)


def parse_paired_tables(block: str) -> list[dict[str, Any]]:
    """The rows of the bench's full paired tables (as printed) back as paired-table rows."""
    from hsv_env.entries import LABELS

    entry_of = {v: k for k, v in LABELS.items()}

    def value(cell: str) -> float:
        return float("nan") if cell == "–" else float(cell.split(" [")[0])

    def interval(cell: str) -> tuple[float, float]:
        low, high = cell.split(" [")[1].rstrip("]").split(", ")
        return (float(low), float(high))

    rows: list[dict[str, Any]] = []
    severity = None
    for line in block.splitlines():
        if m := re.match(r"\*\*(\w+)\*\* \(", line):
            severity = m.group(1)
        elif line.startswith("| ") and not line.startswith("| entry"):
            entry, success, _iqm, mean, _p95, diff, _p, verdict, _excess = (
                c.strip() for c in line.strip().strip("|").split("|")
            )
            floor, reference = (
                entry.endswith(" (floor, not ranked)"),
                entry.endswith(" (reference)"),
            )
            label = entry.removesuffix(" (floor, not ranked)").removesuffix(" (reference)")
            rows.append({
                "entry": entry_of.get(label, label), "label": label, "severity": severity,
                "success_rate": value(success) / 100.0, "mean": value(mean), "mean_ci": interval(mean),
                "diff": value(diff), "floor": floor, "reference": reference,
                "verdict": "reference" if reference else "floor" if floor else verdict,
            })  # fmt: skip
    return rows


def test_readme_results_follow_from_the_results_page():
    """The README's compact table and "which controller when" box are what the bench makes of
    the full public tables on the docs' results page (regenerate both with one run:
    ``python -m hsv_env.bench --out bench_out --update-readme README.md --update-readme
    docs/results.md``)."""
    from hsv_env import evaluation as ev
    from hsv_env.cli.bench import choice_markdown, summary_block

    readme = (ROOT / "README.md").read_text()
    full = _bench_block((ROOT / "docs" / "results.md").read_text(), "bench")
    head = re.match(r"Suite `(\w+)` \((\d+) episodes, (\w+) conditions;.*?Made by `(.*?)`\.", full)
    assert head, "the public table's heading changed"
    rows = parse_paired_tables(full)
    assert {r["severity"] for r in rows} == set(ev.SEVERITIES) and len(rows) >= 4 * 3
    suite, episodes, conditions, cmd = head.groups()
    assert "--update-readme README.md" in cmd and "--update-readme docs/results.md" in cmd
    summary = summary_block(rows, suite, int(episodes), conditions, "tsmc", cmd)
    assert _bench_block(readme, "bench-summary") == summary, (
        "README.md's results table differs from docs/results.md: rerun the bench with both files"
    )
    assert _bench_block(readme, "bench-choice") == choice_markdown(rows, "tsmc"), (
        "README.md's 'which controller when' box differs from docs/results.md's figures"
    )
    assert "<!-- bench:start -->" not in readme, "the full tables live on docs/results.md"


def test_choice_box_follows_the_figures():
    """The box picks the lowest mean of the qualifying entries, and says so when one changes."""
    from hsv_env.cli.bench import choice_markdown

    full = _bench_block((ROOT / "docs" / "results.md").read_text(), "bench")
    rows = parse_paired_tables(full)
    box = choice_markdown(rows, "tsmc")
    line = next(x for x in box.splitlines() if x.startswith("| a model-based law"))
    best = re.search(r"\| `(\w+)` \|", line).group(1)
    from hsv_env import _core

    kinds = set(_core.CONTROLLER_NAMES)  # the model-based laws, mpc among them
    means = {r["entry"]: 0.0 for r in rows if r["entry"] in kinds}
    for r in rows:
        if r["entry"] in kinds and r["severity"] in ("moderate", "severe"):
            means[r["entry"]] += round(r["mean"], 4)
    assert best == min(means, key=lambda n: means[n])
    other = next(n for n in sorted(means) if n != best)
    for r in rows:  # make another sliding-mode law the best under a shift
        if r["entry"] == other and r["severity"] in ("moderate", "severe"):
            r["mean"], r["mean_ci"] = 0.001, (0.0005, 0.0015)
    line = next(x for x in choice_markdown(rows, "tsmc").splitlines() if "model-based" in x)
    assert f"| `{other}` |" in line and "0.0010 / 0.0010 on moderate / severe" in line


def test_readme_stays_a_page_a_user_reads() -> None:
    """The README is a user's page of at most 300 lines; records and derivations live in docs/."""
    readme = Path(__file__).resolve().parents[2] / "README.md"
    lines = readme.read_text().splitlines()
    assert len(lines) <= 300, f"README.md has {len(lines)} lines (at most 300)"


def test_bench_pastes_each_block_where_its_markers_are(tmp_path, capsys):
    """``--update-readme`` fills the blocks a file has and refuses a file that has none."""
    from hsv_env.cli._common import paste
    from hsv_env.cli.bench import main

    text = "a\n<!-- bench-summary:start -->\nold\n<!-- bench-summary:end -->\nb\n"
    out = paste(text, {"bench": "FULL", "bench-summary": "SHORT", "bench-choice": "BOX"})
    assert out == "a\n<!-- bench-summary:start -->\nSHORT\n<!-- bench-summary:end -->\nb\n"
    plain = tmp_path / "plain.md"
    plain.write_text("no markers\n")
    assert (
        main(["--episodes", "1", "--out", str(tmp_path / "o"), "--update-readme", str(plain)]) == 2
    )
    assert "lacks every pair of markers" in capsys.readouterr().err
    assert plain.read_text() == "no markers\n" and not (tmp_path / "o").exists()
