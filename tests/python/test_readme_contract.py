"""The observation table and option lists of the README and of the docs' env page are generated
from the core's contract (``hsv_env._core``); this test fails when they differ. Regenerate with
``HSV_UPDATE_README=1 pytest tests/python/test_readme_contract.py``."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from hsv_env.config import condition_fields_table, env_options_table
from hsv_env.observation import layout_table
from hsv_env.options import reset_options_table

ROOT = Path(__file__).resolve().parents[2]
#: Every file that carries the generated contract tables.
DOCUMENTS = (ROOT / "README.md", ROOT / "docs" / "env.md")
SECTIONS = {
    "observation-layout": layout_table,
    "reset-options": reset_options_table,
    "env-options": env_options_table,
}
#: Tables that only some documents carry (the README stays short): name -> (make, documents).
EXTRA_SECTIONS = {
    "condition-fields": (condition_fields_table, (ROOT / "docs" / "env.md",)),
}


def _block(name: str) -> re.Pattern[str]:
    return re.compile(
        rf"(<!-- generated:{name} [^\n]*-->\n)(.*?)(<!-- end generated -->)", re.DOTALL
    )


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_readme_tables_are_generated_from_the_core(document: Path):
    text = document.read_text()
    updated = text
    sections = dict(SECTIONS)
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


def test_results_page_carries_the_readme_public_table():
    """The bench's public table appears in the README and on the docs' results page, equal."""
    block = re.compile(r"<!-- bench:start -->.*?<!-- bench:end -->", re.DOTALL)
    readme = block.search((ROOT / "README.md").read_text())
    page = block.search((ROOT / "docs" / "results.md").read_text())
    assert readme and page, "the bench markers are missing"
    assert readme.group(0) == page.group(0), (
        "docs/results.md and README.md differ: run python -m hsv_env.bench --update-readme on both"
    )


def test_readme_stays_a_page_a_user_reads() -> None:
    """The README is a user's page of at most 300 lines; records and derivations live in docs/."""
    readme = Path(__file__).resolve().parents[2] / "README.md"
    lines = readme.read_text().splitlines()
    assert len(lines) <= 300, f"README.md has {len(lines)} lines (at most 300)"
