"""The docs stay honest: what the code cites exists, links resolve, nothing cites outside the repo.

Cheap text checks over the repository's own files: every `docs/PAGE.md` (or `docs/PAGE.md#section`)
cited in code, comments or pages names a page and a heading that exist; every relative link of the
pages and the README resolves (file and anchor); and every `NAME.md` mentioned anywhere is a file of
the repository (or one the code writes, such as a study's report.md), so no citation points at notes
that do not ship.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import pytest

THIS_FILE = Path(__file__).resolve()  # its examples are not citations
ROOT = THIS_FILE.parents[2]
SCANNED_DIRS = (
    "trisar_fleet",
    "trisar_gcs",
    "tests",
    "benchmarks",
    "docker",
    "docs",
    "mission_files",
    "fdm_models",
    ".ci",
)
SCANNED_ROOT_FILES = ("README.md", "pyproject.toml")
TEXT_SUFFIXES = frozenset({".py", ".md", ".toml", ".yaml", ".yml", ".xml", ".txt", ".cfg", ""})
PAGES = (
    "index.md",
    "architecture.md",
    "vehicle-mavlink.md",
    "manual-flight.md",
    "study.md",
    "avoidance.md",
    "missions.md",
    "trust.md",
    "testing.md",
    "dask.md",
    "extending.md",
    "trust.md",
    "testing.md",
    "dask.md",
)
WRITTEN_BY_THE_CODE = frozenset(
    {"report.md", "extended.md"}
)  # outputs named in code, not files of the repo

DOCS_CITATION = re.compile(r"docs/([\w.-]+\.md)(?:#([\w-]+))?")
MD_NAME = re.compile(r"(?<![\w/.-])((?:\.\./|[\w.-]+/)*[\w-]+\.md)\b")
MD_LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
OUTSIDE = "shared" + "/"  # spelled apart so this file does not cite it


def _text_files() -> Iterator[Path]:
    for name in SCANNED_ROOT_FILES:
        yield ROOT / name
    for folder in SCANNED_DIRS:
        for path in sorted((ROOT / folder).rglob("*")):
            if not path.is_file() or "__pycache__" in path.parts or path == THIS_FILE:
                continue
            if path.suffix in TEXT_SUFFIXES:
                yield path


@cache
def _read(path: Path) -> str:
    return path.read_text(encoding="utf-8", errors="replace")


def _slug(heading: str) -> str:
    """Return GitHub's anchor of a heading: lower case, punctuation dropped, spaces to '-'."""
    text = re.sub(r"[`*_]|\[([^\]]*)\]\([^)]*\)", r"\1", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


@cache
def _anchors(page: Path) -> frozenset[str]:
    """Return every heading anchor of a Markdown page (repeats get -1, -2, ... as on GitHub)."""
    seen: dict[str, int] = {}
    out: set[str] = set()
    fenced = False
    for line in _read(page).splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        match = None if fenced else HEADING.match(line)
        if match:
            slug = _slug(match.group(2))
            count = seen.get(slug, 0)
            seen[slug] = count + 1
            out.add(slug if count == 0 else f"{slug}-{count}")
    return frozenset(out)


def _where(path: Path, text: str, pos: int) -> str:
    return f"{path.relative_to(ROOT)}:{text.count(chr(10), 0, pos) + 1}"


def test_the_docs_pages_exist() -> None:
    pages = {p.name for p in (ROOT / "docs").glob("*.md")}
    assert set(PAGES) <= pages


def test_every_cited_docs_page_and_section_exists() -> None:
    broken: list[str] = []
    cited = 0
    for path in _text_files():
        text = _read(path)
        for match in DOCS_CITATION.finditer(text):
            cited += 1
            page = ROOT / "docs" / match.group(1)
            anchor = match.group(2)
            if not page.is_file():
                broken.append(f"{_where(path, text, match.start())}: no page {match.group(0)}")
            elif anchor and anchor not in _anchors(page):
                broken.append(f"{_where(path, text, match.start())}: no section {match.group(0)}")
    assert cited > 0, "the code cites no docs/ page: is the scan looking in the right place?"
    assert not broken, "\n".join(broken)


def _link_targets() -> Iterator[tuple[Path, str, int]]:
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = _read(page)
        for match in MD_LINK.finditer(text):
            yield page, match.group(1), match.start()


def test_every_relative_link_of_the_docs_and_readme_resolves() -> None:
    broken: list[str] = []
    for page, target, pos in _link_targets():
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:, ...
            continue
        file_part, _, anchor = target.partition("#")
        dest = (page.parent / file_part).resolve() if file_part else page
        if not dest.exists():
            broken.append(f"{_where(page, _read(page), pos)}: {target} does not exist")
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            broken.append(f"{_where(page, _read(page), pos)}: {target} has no such section")
    assert not broken, "\n".join(broken)


@pytest.mark.parametrize("check", ["outside", "md-names"])
def test_nothing_cites_files_that_do_not_ship(check: str) -> None:
    found: list[str] = []
    for path in _text_files():
        text = _read(path)
        if check == "outside":
            found += [_where(path, text, m.start()) for m in re.finditer(OUTSIDE, text)]
            continue
        for match in MD_NAME.finditer(text):
            name = match.group(1)
            if Path(name).name in WRITTEN_BY_THE_CODE:
                continue
            if not ((ROOT / name).exists() or (path.parent / name).exists()):
                found.append(f"{_where(path, text, match.start())}: {name}")
    assert not found, "\n".join(found)


def test_the_slug_matches_githubs() -> None:
    assert _slug("The paper's results") == "the-papers-results"
    assert _slug("Position targets, goto and missions") == "position-targets-goto-and-missions"
    assert _slug("The `Fleet` seam") == "the-fleet-seam"


def test_the_vehicle_page_names_every_parameter_and_alias() -> None:
    from trisar_fleet.mavlink.endpoint import PX4_ALIASES, px4_offboard_params
    from trisar_fleet.vehicle.params import PARAM_SPECS

    page = _read(ROOT / "docs" / "vehicle-mavlink.md")
    names = [s.name for s in PARAM_SPECS] + list(PX4_ALIASES) + list(px4_offboard_params().names())
    missing = [name for name in names if f"`{name}`" not in page]
    assert not missing, f"docs/vehicle-mavlink.md#parameters does not name {missing}"


def test_the_vehicle_page_names_every_link_counter() -> None:
    from dataclasses import fields

    from trisar_fleet.mavlink.codec import LinkCounters

    page = _read(ROOT / "docs" / "vehicle-mavlink.md")
    missing = [f.name for f in fields(LinkCounters) if f"`{f.name}`" not in page]
    assert not missing, f"docs/vehicle-mavlink.md#bad-input-and-link-statistics lacks {missing}"


def test_the_readme_quick_start_is_what_ci_runs() -> None:
    readme = _read(ROOT / "README.md")
    start = readme.index("## Quick start")
    blocks = re.findall(r"```\n(.*?)\n```", readme[start : readme.index("\n## ", start + 1)], re.S)
    install, tests = blocks[0], blocks[1]
    ci = _read(ROOT / ".ci" / "run")
    for command in install.split(" && "):
        words = command.split()
        if words[:2] == ["pip", "install"]:
            assert f"python3 -m pip install --quiet {' '.join(words[2:])}" in ci, command
        else:
            assert words[:2] == ["trisar", "run"] and "trisar run --out" in ci, command
    for installed in re.findall(r"python3 -m pip install --quiet ([^#\n]+)", ci):
        assert f"pip install {installed.strip()}" in install, installed
    assert tests == "pytest" and ci.rstrip().endswith("pytest")


def test_the_readme_names_every_trisar_command() -> None:
    import argparse

    from trisar_gcs.cli.main import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    readme = _read(ROOT / "README.md")
    listed = re.search(r"`trisar --help` lists every command \(([^)]*)\)", readme)
    assert listed, "README's tour lost its list of commands"
    named = set(re.findall(r"`([\w-]+)`", listed.group(1)))
    assert named == set(sub.choices), (
        f"README lists {sorted(named)}, the CLI has {sorted(sub.choices)}"
    )
