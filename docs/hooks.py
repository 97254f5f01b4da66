"""mkdocs hook (mkdocs.yml ``hooks:``): the citations "docs/<page>.md §N" of the pages, written as
plain text so that they read the same in the repository, become links to section N of that page
on the site. Citations inside code (backticks, fenced blocks) and inside links stay as written."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from markdown.extensions.toc import slugify

DOCS = Path(__file__).resolve().parent
#: "docs/model.md §7.1" (the section optional: "docs/faults.md" links to the page).
CITATION = re.compile(r"(?<![\w/\[.-])docs/([a-z][\w-]*)\.md(?: ?§(\d+(?:\.\d+)*))?(?![\w/])")
#: The segments left as written: fenced blocks, inline code, links and HTML comments.
KEEP = re.compile(r"```.*?```|`[^`\n]*`|\[[^\]\n]*\]\([^)\n]*\)|<!--.*?-->", re.S)
_anchors: dict[str, dict[str, str]] = {}


def anchors(page: str) -> dict[str, str]:
    """Section number -> heading id of docs/<page>.md (the toc extension's slugs)."""
    if page not in _anchors:
        text = (DOCS / f"{page}.md").read_text(encoding="utf-8")
        found = {}
        for m in re.finditer(r"^#{2,4} (\d+(?:\.\d+)*)\.? (.*)$", text, re.M):
            title = re.sub(r"[`*]", "", f"{m.group(1)} {m.group(2)}").strip()
            found.setdefault(m.group(1), slugify(title, "-"))
        _anchors[page] = found
    return _anchors[page]


def link(m: re.Match[str], depth: int) -> str:
    page, section = m.group(1), m.group(2)
    if not (DOCS / f"{page}.md").is_file():
        return m.group(0)
    target = "../" * depth + f"{page}.md"
    if section is not None:
        anchor = anchors(page).get(section)
        if anchor is None:
            return m.group(0)
        target += f"#{anchor}"
    return f"[{m.group(0)}]({target})"


def on_page_markdown(markdown: str, page: Any, **_: Any) -> str:
    depth = page.file.src_uri.count("/")
    out, last = [], 0
    for keep in KEEP.finditer(markdown):
        out.append(CITATION.sub(lambda m: link(m, depth), markdown[last : keep.start()]))
        out.append(keep.group(0))
        last = keep.end()
    out.append(CITATION.sub(lambda m: link(m, depth), markdown[last:]))
    return "".join(out)
