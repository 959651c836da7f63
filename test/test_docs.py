"""The docs stay true to the code: the layout map names every module, the generated tables are current,
every relative link (and #anchor) of the README and docs/ resolves, every repository path they quote in
backticks exists, and the README stays a short entry point."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
REGENERATE = "run `python bench/docs.py` to regenerate"
QUOTED_ROOTS = ("drillstring_sim/", "drillstring_observer/", "bench/", "test/", "config/", "bags/", "docs/")


def _docs_module():
    spec = importlib.util.spec_from_file_location("bench_docs", ROOT / "bench" / "docs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _layout_text() -> str:
    text = (ROOT / "docs" / "development.md").read_text()
    start, end = text.index("<!-- layout -->"), text.index("<!-- /layout -->")
    return text[start:end]


def test_every_module_is_in_the_layout_map():
    docs = _docs_module()
    layout = _layout_text()
    missing = []
    for path in docs.modules():
        heading = f"#### `{path.parent.as_posix()}/`"
        row = f"| `{path.name}` |"
        section = layout.split(heading, 1)[1].split("\n#### ", 1)[0] if heading in layout else ""
        if not section or (path.name != "__init__.py" and row not in section):
            missing.append(path.as_posix())
    assert not missing, f"docs/development.md's layout map lacks {missing}: {REGENERATE}"


def test_generated_blocks_are_current():
    stale = _docs_module().stale()
    assert not stale, f"stale generated docs: {stale}: {REGENERATE}"


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", lambda m: "_" if m.group() == "_" else "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    in_code = False
    for line in page.read_text().splitlines():
        if line.startswith("```"):
            in_code = not in_code
        if in_code or not re.match(r"#{1,6} ", line):
            continue
        slug = _slug(line.lstrip("#"))
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def _links(page: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    return re.findall(r"\]\(([^)\s]+)\)", text)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page):
    bad = []
    for link in _links(page):
        if re.match(r"[a-z]+:", link):
            continue  # http(s), mailto: not checked here
        target, _, anchor = link.partition("#")
        path = (page.parent / target).resolve() if target else page
        if not path.exists():
            bad.append(f"{link} (no such file)")
        elif anchor and path.suffix == ".md" and anchor not in _anchors(path):
            bad.append(f"{link} (no heading #{anchor} in {path.relative_to(ROOT)})")
    assert not bad, f"{page.relative_to(ROOT)}: broken links {bad}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_quoted_paths_exist(page):
    quoted = re.findall(r"`([^`\s*?{}<>]+)`", page.read_text())
    bad = sorted({q for q in quoted if q.startswith(QUOTED_ROOTS) and not (ROOT / q.rstrip("/")).exists()})
    assert not bad, f"{page.relative_to(ROOT)} names paths that do not exist: {bad}"


def test_readme_is_an_entry_point():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines: move detail to docs/"
    first_screen = "\n".join(lines[:15])
    assert "make demo" in first_screen and "make test" in first_screen
