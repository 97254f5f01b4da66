"""Every § citation in the code and the README points at a section that exists in the repository's
docs/model.md or docs/benchmark.md, and nothing cites the old, unpublished MODEL.md/BENCHMARK.md."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCES = [
    *ROOT.glob("src/**/*.rs"),
    *ROOT.glob("tests/**/*.rs"),
    *ROOT.glob("benches/*.rs"),
    *ROOT.glob("python/hsv_env/**/*.py"),
    *ROOT.glob("tests/**/*.py"),
    *ROOT.glob("train/**/*.py"),
    ROOT / "README.md",
    ROOT / "docs" / "model.md",
    ROOT / "docs" / "benchmark.md",
]
CITE = re.compile(r"docs/(model|benchmark)\.md((?:\s*(?:§[\d.]*\d|,|–|and))*)")


def sections(doc: str) -> set[str]:
    text = (ROOT / "docs" / f"{doc}.md").read_text()
    return set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)[. ]", text, re.M))


def citations() -> list[tuple[str, str, str]]:
    found = []
    for path in SOURCES:
        for m in CITE.finditer(path.read_text()):
            for sec in re.findall(r"§([\d.]*\d)", m.group(2)):
                found.append((path.relative_to(ROOT).as_posix(), m.group(1), sec))
    return found


def test_sections_are_numbered_like_the_specification() -> None:
    assert {"1", "2", "3", "3.1", "3.2", "5.3", "6.4", "8", "9", "10.1"} <= sections("model")
    assert {"1", "2", "3", "4", "5"} <= sections("benchmark")


def test_every_citation_points_at_an_existing_section() -> None:
    found = citations()
    assert len(found) > 100, len(found)  # the code cites the documents throughout
    known = {doc: sections(doc) for doc in ("model", "benchmark")}
    missing = [(f, d, s) for f, d, s in found if s not in known[d]]
    assert not missing, missing


def test_no_citation_of_the_unpublished_specification() -> None:
    stale = re.compile(r"(?<![\w/])(MODEL|BENCHMARK)\.md")
    this = Path(__file__).resolve()
    bad = [
        p.relative_to(ROOT).as_posix()
        for p in SOURCES
        if p.resolve() != this and stale.search(p.read_text())
    ]
    assert not bad, bad
