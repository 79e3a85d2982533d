"""Every benchmark, test and tool the docs cite as evidence exists, with the options and test names
they give, so a claim's citation cannot point at something renamed or deleted."""

import re
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted([ROOT / "README.md", *ROOT.glob("docs/*.md")])
# a cited file, optionally with `::test_name` (which may wrap onto the next line)
FILE = re.compile(r"\b((?:benchmarks|tests|tools|docs/examples)/[\w/.-]*\w\.(?:py|json))"
                  r"(?:::\s*(\w+))?")
# a backticked command that runs a benchmark or tool script, with its options
COMMAND = re.compile(r"`(?:\.venv/bin/)?python (?:-m )?((?:benchmarks|tools)/\w+\.py)([^`]*)`")
BARE_TEST = re.compile(r"`(?:(\w+\.py)::\s*)?(test_\w+)`")
BARE_FILE = re.compile(r"`(test_\w+\.py)`")


@cache
def defined_names(path: Path) -> frozenset[str]:
    return frozenset(re.findall(r"^\s*(?:async\s+)?def\s+(\w+)", path.read_text(), re.M))


@cache
def suite_files() -> tuple[Path, ...]:
    return tuple(sorted([*ROOT.glob("tests/**/*.py"), *ROOT.glob("docs/examples/*.py")]))


def citations(page: Path) -> list[str]:
    """What the page cites that does not exist (empty when every citation holds)."""
    text, missing = page.read_text(), []
    for path, name in FILE.findall(text):
        if "NAME" in path:  # the pattern `benchmarks/results/NAME.json`, not a file
            continue
        target = ROOT / path
        if not target.is_file():
            missing.append(path)
        elif name and name not in defined_names(target):
            missing.append(f"{path}::{name}")
    for script, options in COMMAND.findall(text):
        if (ROOT / script).is_file():
            source = (ROOT / script).read_text()
            missing += [f"{script} {flag}" for flag in re.findall(r"(?<!\S)(--[\w-]+)", options)
                        if f'"{flag}"' not in source]
    for filename, name in BARE_TEST.findall(text):
        files = [f for f in suite_files() if not filename or f.name == filename]
        if not any(name in defined_names(f) for f in files):
            missing.append(f"{filename}::{name}" if filename else name)
    missing += [name for name in BARE_FILE.findall(text)
                if not any(f.name == name for f in suite_files())]
    return missing


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_cited_benchmark_test_and_option_exists(page):
    assert citations(page) == []


def anchor(heading: str) -> str:
    """A heading's link anchor as GitHub makes it: lower case, punctuation dropped, spaces to -."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_section_a_page_links_to_exists(page):
    for target, fragment in re.findall(r"\]\(([\w./-]+\.md)#([\w-]+)\)", page.read_text()):
        headings = re.findall(r"^#+ (.+)$", (page.parent / target).read_text(), re.M)
        assert fragment in {anchor(h) for h in headings}, f"{page.name} links {target}#{fragment}"


def test_a_renamed_test_or_option_is_caught(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("Backed by `tests/robotics/test_astar.py::test_no_such_test`, `test_nowhere`,\n"
                    "`benchmarks/gone.py` and `.venv/bin/python benchmarks/conflicts.py --no-flag 3`;\n"
                    "held by tests/robotics/test_astar.py::\ntest_start_equals_goal and "
                    "`.venv/bin/python benchmarks/conflicts.py --runs 5`.")
    assert citations(page) == ["tests/robotics/test_astar.py::test_no_such_test",
                               "benchmarks/gone.py", "benchmarks/conflicts.py --no-flag",
                               "test_nowhere"]
