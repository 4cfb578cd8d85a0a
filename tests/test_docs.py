"""The documentation in docs/ and README.md: links resolve inside the repository,
figures exist and stay small, and the code's PAPER-NOTES citations name real notes."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]
PAPER = ("paper-fig10", "paper-fig11", "paper-fig12", "paper-fig13", "paper-fig14")

_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
_FENCE = re.compile(r"^```.*?^```", re.S | re.M)


def _anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, blanks to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = _FENCE.sub("", page.read_text(encoding="utf-8"))
    return {_anchor(m.group(1)) for m in re.finditer(r"^#+\s+(.*)$", text, re.M)}


def _links(page: Path) -> list[str]:
    text = _FENCE.sub("", page.read_text(encoding="utf-8"))
    return [m.group(1) for m in _LINK.finditer(text)]


def test_docs_exist() -> None:
    names = {p.name for p in DOCS.glob("*.md")}
    assert {
        "README.md",
        "scenario-format.md",
        "result-format.md",
        "paper-notes.md",
        "architecture.md",
    } <= names


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_links_resolve_inside_the_repository(page: Path) -> None:
    links = _links(page)
    assert links or page.name != "README.md", "README.md should link to docs/"
    for link in links:
        if re.match(r"^[a-z]+:", link):
            continue  # a URL outside the repository, not a file
        target, _, anchor = link.partition("#")
        path = (page.parent / target).resolve() if target else page
        assert path.is_file(), f"{page.name}: broken link {link}"
        assert ROOT in path.parents, f"{page.name}: {link} points outside the repository"
        if anchor and path.suffix == ".md":
            assert anchor in _anchors(path), f"{page.name}: no heading #{anchor} in {target}"


def test_readme_does_not_point_outside_the_repository() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "shared/" not in text
    assert "docs/README.md" in text


@pytest.mark.parametrize("name", PAPER)
def test_figures_exist_are_small_and_shown(name: str) -> None:
    figure = DOCS / "figures" / f"{name}.png"
    assert figure.is_file(), "run scripts/make_figures.py"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert figure.stat().st_size < 200_000
    assert f"figures/{name}.png" in (DOCS / "examples.md").read_text(encoding="utf-8")


def test_paper_notes_cited_by_the_code_exist() -> None:
    notes = {
        int(m.group(1))
        for m in re.finditer(
            r"^## (\d+)\. ", (DOCS / "paper-notes.md").read_text(encoding="utf-8"), re.M
        )
    }
    assert notes == set(range(1, len(notes) + 1)), "notes are numbered 1, 2, 3, ..."
    # "PAPER-NOTES 2", "docs/paper-notes.md, note 2", "(note 2)"
    citation = re.compile(
        r"(?:PAPER-NOTES|paper-notes)(?:\.md)?,? (?:note )?(\d+)|\bnotes? (\d+)\)"
    )
    cited = set()
    for source in (ROOT / "src" / "traj4d").rglob("*.py"):
        text = source.read_text(encoding="utf-8")
        cited |= {int(m.group(1) or m.group(2)) for m in citation.finditer(text)}
    assert cited, "no citation found: the pattern is out of date"
    assert cited <= notes, f"cited notes missing from docs/paper-notes.md: {cited - notes}"
