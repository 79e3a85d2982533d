"""Targets as a new user gives them: a module in the current folder, a file path, a broken file.

Through the real CLI in subprocesses started in a temporary folder, without PYTHONPATH: the
current folder must be found the way ``python -m`` finds it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

MODULE = '''
import approxkit as ak

@ak.approximable
def total(xs):
    s = 0
    for x in xs:
        s += x
    return s

def run(case):
    return total(case)

def quality(exact, approx, case):
    return abs(exact - approx) / max(1, abs(exact))

workload = ak.Workload("sums", run=run, cases=[list(range(200))], quality=quality)
'''


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "APPROXKIT_DEBUG")}
    return subprocess.run([sys.executable, "-m", "approxkit", *args], cwd=cwd, env={**env, "COLUMNS": "200"},
                          capture_output=True, text=True, timeout=120)


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    (tmp_path / "sums.py").write_text(MODULE)
    (tmp_path / "broken.py").write_text("import approxkit as ak\n\ndef f(:\n    pass\n")
    (tmp_path / "needs.py").write_text("import numpy\nimport no_such_dependency_xyz\n")
    (tmp_path / "crashes.py").write_text("X = 1\nY = X / 0\n")
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "inner.py").write_text(MODULE)
    return tmp_path


@pytest.mark.parametrize("target", ["sums", "./sums.py", "sums.py", "./sums.py:total", "sums:total",
                                    "./sums.py:workload", "sums:workload"])
def test_sites_finds_a_module_of_the_current_folder_or_a_file(folder, target):
    result = cli("sites", target, "--json", cwd=folder)
    assert result.returncode == 0, result.stderr
    assert [s["id"] for s in json.loads(result.stdout)] == ["sums.total:for_x"]


def test_sites_of_a_workload_are_the_sites_it_names(folder):
    (folder / "named.py").write_text(MODULE + '\nnamed = ak.Workload("n", run=run, cases=[[1]], '
                                     'quality=quality, sites=["sums.total:for_x"])\n'
                                     'import sums\n')
    result = cli("sites", "named:named", "--json", cwd=folder)
    assert result.returncode == 0, result.stderr
    assert [s["id"] for s in json.loads(result.stdout)] == ["sums.total:for_x"]


def test_sites_of_an_attribute_that_is_no_function_names_its_type_in_one_line(folder):
    (folder / "number.py").write_text("workload = 3\n")
    result = cli("sites", "./number.py:workload", cwd=folder)
    assert result.returncode == 2
    assert result.stderr.strip() == (
        "approxkit: error: target is of type int, not a module, a function or an ak.Workload "
        "(target './number.py:workload')")


def test_a_file_inside_a_package_keeps_its_dotted_module_name(folder):
    result = cli("sites", "pkg/inner.py", "--json", cwd=folder)
    assert result.returncode == 0, result.stderr
    assert [s["id"] for s in json.loads(result.stdout)] == ["pkg.inner.total:for_x"]


def test_an_absolute_file_path_works_from_another_folder(folder, tmp_path_factory):
    elsewhere = tmp_path_factory.mktemp("elsewhere")
    result = cli("sites", str(folder / "sums.py"), "--json", cwd=elsewhere)
    assert result.returncode == 0, result.stderr
    assert [s["id"] for s in json.loads(result.stdout)] == ["sums.total:for_x"]


@pytest.mark.parametrize("command", [["sites"], ["profile"], ["hotspots"], ["verify"]])
@pytest.mark.parametrize(
    ("target", "fragments"),
    [
        ("broken", ["cannot import module 'broken'", "SyntaxError", "broken.py:3"]),
        ("./broken.py", ["cannot import module 'broken'", "SyntaxError", "broken.py:3"]),
        ("needs", ["cannot import module 'needs'", "ModuleNotFoundError", "no_such_dependency_xyz",
                   "needs.py:2"]),
        ("crashes", ["cannot import module 'crashes'", "ZeroDivisionError", "crashes.py:2"]),
        ("nowhere", ["cannot import module 'nowhere'", "no such module", "current folder"]),
        ("./nowhere.py", ["file './nowhere.py'", "does not exist"]),
        ("./pkg", ["file './pkg'", "is a directory"]),
    ],
)
def test_a_target_that_fails_to_import_is_one_line_and_exit_2(folder, command, target, fragments):
    ref = target if command == ["sites"] else f"{target}:workload"
    extra = ["--config", "{}"] if command == ["verify"] else []
    result = cli(*command, ref, *extra, cwd=folder)
    assert result.returncode == 2, (result.stdout, result.stderr)
    line = result.stderr.strip()
    assert "\n" not in line and "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in line


def test_profile_runs_a_workload_given_as_a_file(folder):
    result = cli("profile", "./sums.py:workload", "--levels", "modulo:0.5", "--max-error", "0.6",
                 "--repeat", "1", "--min-window", "0.001", "--no-progress",
                 "--db", str(folder / "s.sqlite"), cwd=folder)
    assert result.returncode == 0, result.stderr
    assert "recommended under max error 0.6" in result.stdout
