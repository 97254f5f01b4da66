"""The repository speaks of the project alone: no development history in its tracked text.

No account of who worked when, no tracker item numbers, no
timestamps or hours of the day, no commit hashes in prose, comments, configs or docs. What
changed between versions goes to CHANGELOG.md, and a figure states its command and its machine.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
THIS = Path(__file__).resolve()

#: Each pattern with what it catches.
PATTERNS: dict[str, re.Pattern[str]] = {
    # a working period of development, not an API's object of that name (``requests.S...()``)
    "ses" + "sion": re.compile(r"(?<![.\w])ses" + r"sions?\b(?!\()", re.IGNORECASE),
    "tracker item": re.compile(
        r"\b(?:issues?|tickets?|pull requests?|PRs?)\s*#?\d+\b|(?<![\w&/#])#\d{1,5}\b",
        re.IGNORECASE,
    ),
    "timestamp": re.compile(r"\b\d{4}-\d\d-\d\d[ T]\d\d:\d\d"),
    "hour (UTC)": re.compile(r"\b\d{1,2}:\d\d(?::\d\d)? ?UTC\b"),
    "hour of the day": re.compile(r"\b(?:at|by|from|until|since|before|after)\s+\d{1,2}:\d\d\b"),
    "date": re.compile(r"\b20\d\d-\d\d-\d\d\b"),
    # 7–40 lowercase hex characters with at least one digit and one letter, standing alone
    # (not part of a longer word, path, number or 0x literal)
    "commit hash": re.compile(
        r"(?<![\w.\-/])(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,40}(?![\w\-])"
    ),
}

#: Text files whose content is prose, code, comments or configuration. Data files (JSON, CSV:
#: seeds, hashes of packaged artefacts, recorded metadata) and lock files are not prose.
TEXT_SUFFIXES = (
    ".md",
    ".py",
    ".pyi",
    ".rs",
    ".toml",
    ".yaml",
    ".yml",
    ".cff",
    ".txt",
    ".cfg",
    ".sh",
)
TEXT_NAMES = ("Makefile", "run", ".gitignore")


def tracked_text_files() -> list[Path]:
    out = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    files = []
    for name in out.split("\0"):
        if not name:
            continue
        path = ROOT / name
        if path.resolve() == THIS or not path.is_file():
            continue
        if path.suffix in TEXT_SUFFIXES or path.name in TEXT_NAMES:
            files.append(path)
    return files


def findings(text: str) -> list[tuple[str, str]]:
    """Every (pattern name, matched text) in ``text``."""
    return [(name, m.group(0)) for name, p in PATTERNS.items() for m in p.finditer(text)]


@pytest.mark.parametrize(
    "sample",
    [
        # built from parts, so that the words this test forbids never stand in a tracked file
        "as this " + "ses" + "sion measured",
        "the founding " + "Ses" + "sion's policy",
        "the target of " + "is" + "sue 11",
        "see #" + "12 for the fix",
        "run at 2026-12-15 15:17",
        "figures of 15:20 UTC",
        "an earlier run at 14:45 gave",
        "measured on 2026-12-14",
        "first run at commit `9e9d03d`",
        "rerun at f18a643 gave",
    ],
)
def test_each_pattern_catches_its_kind(sample: str) -> None:
    assert findings(sample), sample


@pytest.mark.parametrize(
    "sample",
    [
        "seed 0x0A17_17DE mixes the sub-env's seed",
        "a 4-frame history, 10 M steps, 1 024 episodes",
        "the ratio is 2.02, the lane path avx512",
        "the profile is `random`, t0 = 1 s, steps 45-54",
        "see docs/model.md §5.2 and the API of gymnasium 1.1",
        "colour #1f77b4 and the Rust attribute #[derive(Debug)]",
        "an API's requests." + "Ses" + "sion() object and a " + "ses" + "sionless design",
        "a deadbeef word has no digit; 1234567 has no letter",
    ],
)
def test_legitimate_content_is_not_flagged(sample: str) -> None:
    assert not findings(sample), findings(sample)


def test_tracked_text_speaks_of_the_project_alone() -> None:
    files = tracked_text_files()
    assert len(files) > 50, len(files)  # the listing works: the repository has its sources
    bad = []
    for path in files:
        text = path.read_text(errors="replace")
        for name, match in findings(text):
            bad.append(f"{path.relative_to(ROOT).as_posix()}: {name}: {match!r}")
    assert not bad, "development history in tracked files:\n" + "\n".join(bad)
