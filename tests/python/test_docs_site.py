"""The documentation site builds (mkdocs --strict) and renders: no raw Sphinx role in a built
page (the docstrings use mkdocstrings cross-references), the "docs/<page>.md §N" citations are
links to their section, and wide tables scroll in place."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: A Sphinx role as written in a reStructuredText docstring (``:class:`Name```).
RAW_ROLE = re.compile(r":(?:py:)?(class|func|meth|mod|data|attr|exc|obj|const|ref):[`<]")


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    r = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(out)],
        cwd=ROOT, capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    return out


def test_no_raw_role_in_the_package_docstrings() -> None:
    bad = [
        f"{p.relative_to(ROOT)}:{i}"
        for p in sorted((ROOT / "python" / "hsv_env").rglob("*.py*"))
        if p.suffix in (".py", ".pyi")
        for i, line in enumerate(p.read_text().splitlines(), start=1)
        if RAW_ROLE.search(line)
    ]
    assert not bad, bad


def test_no_raw_role_in_the_built_site(site: Path) -> None:
    pages = sorted(site.rglob("*.html"))
    assert (site / "api" / "index.html") in pages
    bad = [p.relative_to(site).as_posix() for p in pages if RAW_ROLE.search(p.read_text())]
    assert not bad, bad
    api = (site / "api" / "index.html").read_text()
    # the docstrings' cross-references resolve to links on the API page
    assert api.count('class="autorefs autorefs-internal"') > 100


def test_citations_are_links_to_their_section(site: Path) -> None:
    env = (site / "env" / "index.html").read_text()
    # "docs/model.md §8" (the envelope) in the env page's source, a link in its HTML
    assert "docs/model.md §8" in (ROOT / "docs" / "env.md").read_text()
    link = re.search(r'<a href="([^"]+)">docs/model\.md §8</a>', env)
    assert link is not None
    target, anchor = link.group(1).split("#")
    assert target == "../model/" and f'id="{anchor}"' in (site / "model" / "index.html").read_text()
    plain = re.findall(r"(?<![\w/\">\[])docs/(?:model|benchmark)\.md §[\d.]*\d", env)
    assert not plain, plain


def test_wide_tables_scroll_in_place(site: Path) -> None:
    css = (ROOT / "docs" / "stylesheets" / "extra.css").read_text()
    assert re.search(r"\.md-typeset table:not\(\[class\]\)\s*\{[^}]*overflow-x:\s*auto", css)
    assert "stylesheets/extra.css" in (site / "results" / "index.html").read_text()
