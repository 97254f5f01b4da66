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


# ----------------------------------------------------------- commands and paths the docs name
USER_DOCS = [
    ROOT / "README.md",
    ROOT / "train" / "README.md",
    *sorted((ROOT / "docs").glob("*.md")),
    *sorted((ROOT / "docs").glob("*/*.md")),
]
COMMAND = re.compile(r"python -m (hsv_env(?:\.[a-z_]+)+)((?:[ \t]+(?:\\\n\s*)?[^\s`|;&)]+)*)")
REPO_PATH = re.compile(
    r"(?<![\w/.-])((?:src|python|train|tests|examples|benches|docs)/[\w./-]+"
    r"\.(?:pyi|py|rs|yaml|md|json|toml|png))(?!\w)"
)


def command_flags(text: str) -> list[tuple[str, str]]:
    """(module, --flag) of every ``python -m hsv_env.X ... --flag`` on one line of ``text``."""
    return [
        (m.group(1), flag)
        for m in COMMAND.finditer(text)
        for flag in re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", m.group(2))
    ]


def test_command_flags_parse_a_documented_command_line() -> None:
    text = "run `python -m hsv_env.bench --policy runs/mine --episodes 25` then `make`"
    assert command_flags(text) == [("hsv_env.bench", "--policy"), ("hsv_env.bench", "--episodes")]


def test_every_documented_flag_is_an_option_of_its_command() -> None:
    """``python -m hsv_env.X --flag`` in the README and the docs: X exists and takes --flag."""
    import subprocess
    import sys

    helps: dict[str, str] = {}
    wrong = []
    for doc in USER_DOCS:
        for module, flag in command_flags(doc.read_text()):
            if module not in helps:
                r = subprocess.run(
                    [sys.executable, "-m", module, "--help"], capture_output=True, text=True
                )
                helps[module] = r.stdout if r.returncode == 0 else ""
            if not re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", helps[module]):
                wrong.append((doc.relative_to(ROOT).as_posix(), module, flag))
    assert len(helps) >= 8, sorted(helps)
    assert not wrong, wrong


def test_every_repository_path_the_docs_name_exists() -> None:
    missing = [
        (doc.relative_to(ROOT).as_posix(), m.group(1).rstrip("."))
        for doc in USER_DOCS
        for m in REPO_PATH.finditer(doc.read_text())
        if not (ROOT / m.group(1).rstrip(".")).exists()
    ]
    assert not missing, missing
