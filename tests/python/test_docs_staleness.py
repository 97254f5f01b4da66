"""Staleness of the docs that a test can see: every repository path the pages cite exists, and a
release version they name is the crate's (``Cargo.toml``)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: The pages (the changelog names the paths and releases of its time: neither test reads it).
PAGES = sorted([ROOT / "README.md", ROOT / "CHANGELOG.md", *(ROOT / "docs").rglob("*.md")])
#: A repository path in backticks: a top-level folder of the project, then a path.
PATH = re.compile(r"`((?:src|python|tests|train|examples|docs|benches)/[A-Za-z0-9_./-]+)`")


def _cited(text: str) -> list[str]:
    out = []
    for m in PATH.finditer(text):
        p = m.group(1).rstrip(".")
        if any(c in p for c in "*<>") or p.endswith("/"):
            continue
        out.append(p)
    return out


@pytest.mark.parametrize(
    "page", [p for p in PAGES if p.name != "CHANGELOG.md"], ids=lambda p: str(p.relative_to(ROOT))
)
def test_every_cited_path_exists(page: Path) -> None:
    missing = [p for p in _cited(page.read_text()) if not (ROOT / p).exists()]
    assert not missing, f"{page.relative_to(ROOT)} cites paths that do not exist: {missing}"


def test_a_named_release_is_the_crates() -> None:
    cargo = (ROOT / "Cargo.toml").read_text()
    version = re.search(r'^version = "([^"]+)"', cargo, re.M).group(1)  # [package] comes first
    named = re.compile(r"\b(?:[Vv]ersion|hsv_env|release) (\d+\.\d+(?:\.\d+)?)\b")
    wrong = []
    for page in PAGES:
        if page.name == "CHANGELOG.md":  # the history names every release
            continue
        for m in named.finditer(page.read_text()):
            if not version.startswith(m.group(1)):
                wrong.append((str(page.relative_to(ROOT)), m.group(0)))
    assert not wrong, f"the crate is {version}; the docs name {wrong}"


def test_the_cited_path_pattern_sees_a_path() -> None:
    assert _cited("see `src/planner.rs` and `python/hsv_env/faults.py`.") == [
        "src/planner.rs", "python/hsv_env/faults.py"
    ]  # fmt: skip
    assert _cited("`src/*.rs` and `docs/`") == []
