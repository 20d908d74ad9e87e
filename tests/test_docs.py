"""The README and docs/ stay true to the code: docs/cli.md's reference is what the parser renders, the README's
command list names exactly the parser's commands, and every relative link points at a file (and heading) that exists."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from harness.cli import build_parser
from harness.cli_docs import commands, render_reference, with_reference

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^```.*?^```", re.S | re.M)


def relative_links(text: str) -> list[str]:
    """The link targets of Markdown text outside fenced code and inline code, less web links."""
    prose = re.sub(r"`[^`\n]*`", "", FENCE.sub("", text))
    return [t for t in LINK.findall(prose) if not re.match(r"[a-z][a-z0-9+.-]*:", t)]


def anchors(text: str) -> set[str]:
    """The anchors GitHub gives a Markdown file's headings: lower case, punctuation dropped, spaces to hyphens."""
    headings = re.findall(r"^#+ (.+)$", FENCE.sub("", text), re.M)
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-") for h in headings}


def broken(page: Path, target: str) -> bool:
    """Whether a relative link of `page` misses: its file does not exist, or a Markdown file lacks its anchor."""
    path, _, anchor = target.partition("#")
    file = page.parent / path if path else page
    if not file.exists():
        return True
    return bool(anchor) and file.suffix == ".md" and anchor not in anchors(file.read_text())


def test_the_cli_reference_is_what_the_parser_renders() -> None:
    committed = (ROOT / "docs" / "cli.md").read_text()
    fresh = with_reference(committed, render_reference(build_parser()))
    assert committed == fresh, "docs/cli.md is stale: run `.venv/bin/python -m harness.cli_docs` and commit it"


def test_the_reference_has_every_command_and_flag() -> None:
    reference = render_reference(build_parser())
    for command, _, parser in commands(build_parser()):
        assert f"### `{command}`" in reference
        for flag in (s for a in parser._actions for s in a.option_strings if s not in ("-h", "--help")):
            assert f"`{flag}`" in reference.split(f"### `{command}`")[1].split("### ")[0], (command, flag)


def test_the_readme_lists_exactly_the_parser_commands() -> None:
    """Each "- `harness ..." line of the README's Commands section names one command; every command has one."""
    section = (ROOT / "README.md").read_text().split("\n## Commands\n")[1].split("\n## ")[0]
    lines = [line.removeprefix("- `") for line in section.splitlines() if line.startswith("- `harness ")]
    known = [command for command, _, _ in commands(build_parser())]
    named = [max((c for c in known if re.match(re.escape(c) + r"[ `]", line)), key=len, default=line) for line in lines]
    assert sorted(named) == sorted(known)


def test_relative_links_finds_links_and_skips_code_and_urls() -> None:
    text = "[a](docs/x.md#part) ![b](img.png) [c](https://e.org) [d](#here) `[e](f.md)`\n```\n[g](h.md)\n```\n"
    assert relative_links(text) == ["docs/x.md#part", "img.png", "#here"]
    assert anchors("# The lock, and `harness run`\n```\n# not a heading\n```\n") == {"the-lock-and-harness-run"}


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_points_at_a_file(page: Path) -> None:
    missing = [t for t in relative_links(page.read_text()) if broken(page, t)]
    assert missing == [], f"{page.relative_to(ROOT)} links to files or headings that do not exist: {missing}"
