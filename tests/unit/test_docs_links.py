"""Every relative link of the Markdown pages (README.md, docs/, links/README.md) resolves: the file
or folder exists, and an `#anchor` names a heading of the page it points to (the anchor GitHub
makes of it). Links with a scheme (https:, mailto:) are not followed; links inside code are no
links. The checker itself is tested on a small tree with a broken file and a broken anchor."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SKIPPED_DIRS = {".git", ".venv", "build", "runs", "node_modules", "__pycache__"}

FENCE = re.compile(r"^\s{0,3}(```|~~~)")
HEADING = re.compile(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
CODE_SPAN = re.compile(r"(`+)(.+?)\1")
INLINE_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]*)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE_DEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$")
HTML_ID = re.compile(r"<a\s+(?:name|id)=\"([^\"]+)\"")
SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def markdown_pages(root: Path) -> list[Path]:
    """The Markdown files of the tree, outside the build, the virtual environment and run folders."""
    pages = []
    for path in sorted(root.rglob("*.md")):
        if not SKIPPED_DIRS.intersection(path.relative_to(root).parts[:-1]):
            pages.append(path)
    return pages


def _prose_lines(text: str):
    """(line number, line) of the lines outside code blocks, with code spans blanked. A fenced block
    runs between ``` (or ~~~) lines; an indented one is lines indented by 4 spaces or more after a
    blank line or another such line (after a line of prose they continue its paragraph)."""
    fenced = False
    previous = "blank"
    for number, line in enumerate(text.splitlines(), 1):
        if FENCE.match(line):
            fenced = not fenced
            previous = "code"
            continue
        if fenced:
            continue
        if not line.strip():
            previous = "blank" if previous != "code" else "code"
            continue
        if line.startswith("    ") and previous in ("blank", "code"):
            previous = "code"
            continue
        previous = "prose"
        yield number, CODE_SPAN.sub(lambda m: " " * len(m.group(0)), line)


def github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: its text as rendered (code marks and emphasis stars gone, a
    link's text kept), lower case, every character but letters, digits, '_', '-' and spaces
    dropped, spaces as '-'."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)
    text = text.replace("`", "").replace("*", "")
    text = re.sub(r"<[^>]+>", "", text).strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors_of(page: Path) -> set[str]:
    """Every anchor of a page: its headings' (a repeated one as name-1, name-2, ...) and explicit
    <a name|id="..."> ones."""
    anchors: set[str] = set()
    seen: dict[str, int] = {}
    text = page.read_text(encoding="utf-8")
    fenced = False
    for line in text.splitlines():
        if FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            continue
        heading = HEADING.match(line)
        if heading:
            slug = github_anchor(heading.group(2))
            count = seen.get(slug, 0)
            seen[slug] = count + 1
            anchors.add(slug if count == 0 else f"{slug}-{count}")
    anchors.update(HTML_ID.findall(text))
    return anchors


def links_of(page: Path) -> list[tuple[int, str]]:
    """(line number, target) of every inline link, image and reference definition of a page."""
    found = []
    for number, line in _prose_lines(page.read_text(encoding="utf-8")):
        found += [(number, target) for target in INLINE_LINK.findall(line)]
        definition = REFERENCE_DEF.match(line)
        if definition:
            found.append((number, definition.group(1)))
    return found


def broken_links(page: Path, root: Path) -> list[str]:
    """What is wrong with the page's relative links, one line each ('' when all resolve)."""
    problems = []
    for number, target in links_of(page):
        if not target or SCHEME.match(target):
            continue
        path_part, _, anchor = target.partition("#")
        dest = (page.parent / path_part).resolve() if path_part else page
        where = f"{page.relative_to(root)}:{number}: ({target})"
        if not dest.exists():
            problems.append(f"{where}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors_of(dest):
            problems.append(f"{where}: {dest.relative_to(root)} has no heading with the anchor #{anchor}")
    return problems


def test_the_pages_checked_include_the_readme_and_every_docs_page():
    pages = {p.relative_to(ROOT).as_posix() for p in markdown_pages(ROOT)}
    assert "README.md" in pages and "links/README.md" in pages
    assert {f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md")} <= pages


@pytest.mark.parametrize("page", markdown_pages(ROOT), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_relative_link_resolves(page):
    problems = broken_links(page, ROOT)
    assert not problems, "\n".join(problems)


def test_the_readme_links_into_docs():
    targets = [t for _, t in links_of(ROOT / "README.md")]
    assert sum(t.startswith("docs/") for t in targets) >= 10, targets


def test_github_anchors_of_headings_like_ours():
    assert github_anchor("Who answers which tick (`next_seq`)") == "who-answers-which-tick-next_seq"
    assert github_anchor("Seq policy: ticks only go forward") == "seq-policy-ticks-only-go-forward"
    assert github_anchor("What `make bench` prints") == "what-make-bench-prints"
    assert github_anchor("Variants: `extends:`") == "variants-extends"
    assert github_anchor("The C++ unit tests") == "the-c-unit-tests"
    assert github_anchor("The unit lane's guard") == "the-unit-lanes-guard"
    assert github_anchor("A plant without a clock (`tick_on: nav`)") == "a-plant-without-a-clock-tick_on-nav"


def test_the_checker_finds_a_missing_file_and_a_missing_anchor(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "a.md").write_text("# A\n\n## Two words\n\n## Two words\n\n```\n# not a heading\n```\n")
    page = tmp_path / "README.md"
    page.write_text(
        "[ok](docs/a.md) [ok](docs/a.md#two-words) [ok](docs/a.md#two-words-1) [ok](#top)\n"
        "# Top\n"
        "[web](https://example.org/x.md) `[code](nothing.md)`\n"
        "\n    [indented code](nothing.md)\n\n"
        "[gone](docs/b.md) ![gone](docs/p.png) [bad](docs/a.md#not-a-heading) [bad](#nowhere)\n"
        "[ref]: docs/c.md\n")
    problems = broken_links(page, tmp_path)
    assert [p.split(": (")[1].split(")")[0] for p in problems] == [
        "docs/b.md", "docs/p.png", "docs/a.md#not-a-heading", "#nowhere", "docs/c.md"], problems
    assert all(p.startswith("README.md:") for p in problems)
