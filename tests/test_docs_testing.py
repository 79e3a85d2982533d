"""docs/testing.md shows the example files as they are, and they do what the page says;
no page of the docs points outside the repository."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "docs" / "examples"
PAGE = (ROOT / "docs" / "testing.md").read_text()


def blocks(kind: str) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", PAGE, re.S)


def run(*args: str, cwd: Path = EXAMPLES) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600, env={**os.environ, "PYTHONPATH": str(EXAMPLES),
                                            "COLUMNS": "100"})


def shown_output(command: str) -> list[str]:
    """The lines the page shows after ``$ command`` (up to the next ``$`` or the block's end)."""
    for block in blocks("text"):
        lines = block.splitlines()
        if f"$ {command}" in lines:
            after = lines[lines.index(f"$ {command}") + 1:]
            return after[:next((i for i, line in enumerate(after) if line.startswith("$ ")), len(after))]
    raise AssertionError(f"the page shows no `$ {command}`")


def test_the_page_shows_the_example_files_verbatim():
    python = blocks("python")
    assert (EXAMPLES / "test_fleet_safety.py").read_text() in python
    assert (EXAMPLES / "own_planner_safety.py").read_text() in python
    assert json.loads(blocks("json")[0]) == json.loads((EXAMPLES / "deployed.json").read_text())


def test_the_example_test_file_passes_exactly_and_catches_the_deployed_config():
    exact = run("-m", "pytest", "-p", "no:cacheprovider", "test_fleet_safety.py")
    assert exact.returncode == 0 and "3 passed" in exact.stdout, exact.stdout[-3000:]
    deployed = run("-m", "pytest", "-p", "no:cacheprovider", "-o", "addopts=", "test_fleet_safety.py",
                   "--approx-config", "deployed.json")  # a project's own settings, not ours (-q)
    assert deployed.returncode == 1 and "1 failed, 2 passed" in deployed.stdout, deployed.stdout[-3000:]
    assert "approxkit config: robotics.astar.astar:open_scan=modulo:0.75" in deployed.stdout
    shown = next(line for line in PAGE.splitlines() if line.startswith("E   AssertionError: REJECTED"))
    assert shown.split("AssertionError: ")[1] in deployed.stdout


def test_the_own_planner_example_prints_what_the_page_shows():
    done = run("own_planner_safety.py")
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == shown_output("python own_planner_safety.py")


def test_approxkit_verify_uses_the_own_constraint():
    config = json.dumps({"own_planner_safety.route:weight": "value:3.0"})
    done = run("-m", "approxkit", "verify", "own_planner_safety:workload", "--config", config)
    assert done.returncode == 1, done.stderr
    text = " ".join(done.stdout.split())
    assert "MyFleetSafety: REJECTED; fleets: 3, induced conflicts: 2" in text
    accepted = run("-m", "approxkit", "verify", "own_planner_safety:workload", "--config",
                   json.dumps({"own_planner_safety.route:weight": "value:1.5"}))
    assert accepted.returncode == 0, accepted.stdout + accepted.stderr


@pytest.mark.parametrize("page", sorted([*ROOT.glob("docs/*.md"), ROOT / "README.md"]),
                         ids=lambda p: p.name)
def test_docs_point_only_inside_the_repository(page):
    text = page.read_text()
    assert "../shared" not in text and "/work/" not in text
    for target in re.findall(r"\]\(([^)#\s]+)", text):
        if re.match(r"[a-z]+://|mailto:", target):
            continue
        resolved = (page.parent / target).resolve()
        assert resolved.is_relative_to(ROOT) and resolved.exists(), f"{page.name} links {target}"
