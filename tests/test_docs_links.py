"""The repository carries its own specification, and nothing points outside it.

A user who clones the repository or installs the wheel must be able to follow every reference:
the README, the documentation pages, the examples and the source cite the project's own theory
pages (``docs/theory/model.md §3``), never files that live elsewhere (the specification files
the project was first written from, a sibling ``shared/`` folder, absolute paths of one
machine). Pages and comments say what the code does, not which issue asked for it.

Checked by reading the files (no Sphinx): every reference outside the repository and every
"issue N" wording is reported with its file and line; every ``docs/theory/<page>.md §N``
citation names a page that exists and a section it has; every relative Markdown link in the
README and the pages reaches a file of the checkout.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import flexaero_sym
from conftest import ROOT

DOCS = ROOT / "docs"
THEORY = DOCS / "theory"
PACKAGE = Path(flexaero_sym.__file__).resolve().parent

#: Built or generated at build time, not part of the checkout's text.
BUILT = ("_build", "_generated", "gallery")
TEXT_SUFFIXES = {".py", ".md", ".rst", ".txt", ".toml", ".cfg", ".jinja", ".j2", ".c", ".h",
                 ".tex", ".json", ".yml", ".yaml"}

#: What must not appear, with what it means (shown in the failure), and a substring that every
#: match contains (the generated sources are megabytes: the regular expression runs only on
#: files that contain it).
FORBIDDEN = [
    (re.compile(r"\.\./shared\b|\bshared/(spec|reference)\b"), "a path outside the repository",
     "shared"),
    (re.compile(r"\b(MODEL|PASS|CONTROL|SPATIAL|VECTORS)\.md\b"),
     "a specification file that is not in the repository (cite docs/theory/<page>.md)", ".md"),
    (re.compile(r"(?<![\w.])/work/"), "an absolute path of one machine", "/work/"),
    (re.compile(r"\bissues?\s+#?\d+", re.IGNORECASE), "an issue number", "issue"),
]

CITATION = re.compile(r"docs/theory/(\w+)\.md((?:\s*§\s*\d+(?:\s*[–-]\s*§?\s*\d+)?"
                      r"(?:\s*(?:,|and)\s*§?\s*\d+(?:\s*[–-]\s*§?\s*\d+)?)*)?)")
MARKDOWN_LINK = re.compile(r"\]\(([^)\s]+)\)")


def _text_files(root: Path, skip: tuple[str, ...] = ()) -> list[Path]:
    return sorted(p for p in root.rglob("*")
                  if p.is_file() and p.suffix in TEXT_SUFFIXES
                  and not any(part in BUILT or part == "__pycache__" for part in p.relative_to(root).parts)
                  and p.name not in skip)


def _documentation() -> list[Path]:
    """README, docs (the architecture page excepted: it moves with the code) and examples."""
    return ([ROOT / "README.md"] + _text_files(DOCS, skip=("ARCHITECTURE.md",))
            + _text_files(ROOT / "examples"))


def _code() -> list[Path]:
    """The installed package (runtime, generator, generated models), tests, bench, the map."""
    return (_text_files(PACKAGE) + _text_files(ROOT / "tests", skip=(Path(__file__).name,))
            + _text_files(ROOT / "bench") + [DOCS / "ARCHITECTURE.md"])


AREAS = {"documentation": _documentation, "code": _code}
# The code's comments are moved onto the theory pages by the restructuring of the package;
# until that lands, the "code" area is expected to fail (remove the mark once it passes).
AREA_PARAMS = ["documentation", "code"]


def _display(path: Path) -> str:
    for base, label in ((PACKAGE, "flexaero_sym/"), (ROOT, "")):
        if path.is_relative_to(base):
            return label + str(path.relative_to(base))
    return str(path)


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        return ""


def _lines(path: Path):
    yield from enumerate(_read(path).splitlines(), start=1)


def _forbidden_in(path: Path) -> list[str]:
    text = _read(path)
    folded = text.lower()
    found = []
    for pattern, why, hint in FORBIDDEN:
        if hint.lower() not in folded:
            continue
        for match in pattern.finditer(text):
            number = text.count("\n", 0, match.start()) + 1
            found.append(f"{_display(path)}:{number}: {why}: {match.group(0)!r}")
    return found


def _sections(page: Path) -> set[int]:
    """The numbers of a theory page's numbered level-2 headings (``## 3. Aerodynamic loads``)."""
    return {int(m.group(1)) for m in re.finditer(r"^## (\d+)\.", page.read_text(encoding="utf-8"),
                                                 re.MULTILINE)}


def _cited_sections(spec: str) -> list[int]:
    numbers = []
    for part in re.split(r",|and", spec):
        bounds = [int(n) for n in re.findall(r"\d+", part)]
        numbers.extend(range(bounds[0], bounds[-1] + 1) if bounds else [])
    return numbers


def test_the_theory_pages_hold_the_numbered_sections_the_code_cites():
    expected = {"model": 7, "pass": 5, "control": 4, "spatial": 4}
    for page, count in expected.items():
        assert _sections(THEORY / f"{page}.md") == set(range(1, count + 1)), page
    assert (THEORY / "vectors.md").is_file()


@pytest.mark.parametrize("area", AREA_PARAMS)
def test_nothing_points_outside_the_repository(area):
    files = AREAS[area]()
    assert files, f"no files found for {area}"
    found = [hit for path in files for hit in _forbidden_in(path)]
    assert not found, "\n".join(found)


@pytest.mark.parametrize("area", sorted(AREAS))
def test_theory_citations_name_existing_pages_and_sections(area):
    bad = []
    for path in AREAS[area]():
        if "docs/theory/" not in _read(path):
            continue
        for number, line in _lines(path):
            for match in CITATION.finditer(line):
                page = THEORY / f"{match.group(1)}.md"
                if not page.is_file():
                    bad.append(f"{_display(path)}:{number}: no page {match.group(0)!r}")
                    continue
                missing = set(_cited_sections(match.group(2) or "")) - _sections(page)
                if missing:
                    bad.append(f"{_display(path)}:{number}: {page.name} has no § {sorted(missing)}")
    assert not bad, "\n".join(bad)


def test_relative_links_of_the_readme_and_the_pages_reach_files_of_the_checkout():
    pages = [ROOT / "README.md"] + [p for p in _text_files(DOCS) if p.suffix == ".md"]
    broken = []
    for page in pages:
        for number, line in _lines(page):
            for target in MARKDOWN_LINK.findall(line):
                target = target.split("#", 1)[0]
                if not target or re.match(r"[a-z]+:", target):
                    continue  # an anchor on the same page, or a URL
                resolved = (page.parent / target).resolve()
                # Pages written at build time (the configuration reference, the API) are linked
                # from the site only.
                if DOCS / "_generated" in resolved.parents:
                    continue
                if not resolved.exists():
                    broken.append(f"{_display(page)}:{number}: {target}")
    assert not broken, "\n".join(broken)


def test_the_checks_catch_what_they_are_for():
    # Each forbidden pattern matches a typical offender and leaves the project's citations alone.
    offenders = ["see ../shared/spec/MODEL.md §3", "as PASS.md says", "/work/main/src",
                 "Control (issue 13, core)", "fixes issues #4"]
    for text in offenders:
        assert any(p.search(text) and hint in text.lower() for p, _, hint in FORBIDDEN), text
    for text in ("docs/theory/model.md §3", "docs/SPATIAL_DERIVATION.md", "an issue with N",
                 "/nfs/work/x", "[the model](theory/model.md)"):
        assert not any(p.search(text) for p, _, _ in FORBIDDEN), text
    match = CITATION.search("docs/theory/pass.md §2–§4 and §5")
    assert match and _cited_sections(match.group(2)) == [2, 3, 4, 5]
