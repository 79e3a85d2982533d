"""``approxkit sites`` through the real console script, in a subprocess."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

MODULE = '''
import approxkit as ak

@ak.approximable
def smooth(xs):
    out = []
    for i in range(1, len(xs) - 1):
        out.append((xs[i - 1] + xs[i] + xs[i + 1]) / 3)
    for x in xs:
        if x < 0:
            break
    return ak.endorse(out, check=lambda o: len(o) == len(xs) - 2)
'''


LINES = MODULE.splitlines()
BREAK_LINE = next(i for i, line in enumerate(LINES, 1) if line.strip() == "break")
RANGE_LOOP_LINE = next(i for i, line in enumerate(LINES, 1) if "for i in range" in line)


def approxkit_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(cwd), "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "approxkit", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.fixture
def project(tmp_path: Path) -> Path:
    (tmp_path / "signal_demo.py").write_text(MODULE)
    return tmp_path


def test_sites_json_lists_sites_levels_and_blockers(project):
    result = approxkit_cli("sites", "signal_demo", "--json", cwd=project)
    assert result.returncode == 0, result.stderr
    sites = {s["id"]: s for s in json.loads(result.stdout)}
    assert set(sites) == {"signal_demo.smooth:for_i", "signal_demo.smooth:for_x", "signal_demo.smooth:endorse"}
    assert sites["signal_demo.smooth:for_i"]["levels"][0] == "modulo:0.2"
    assert sites["signal_demo.smooth:for_x"]["blockers"] == [f"break at line {BREAK_LINE}"]
    assert sites["signal_demo.smooth:for_i"]["where"].endswith(f"signal_demo.py:{RANGE_LOOP_LINE}")


def test_sites_table_for_a_function_target(project):
    result = approxkit_cli("sites", "signal_demo:smooth", cwd=project)
    assert result.returncode == 0, result.stderr
    assert "signal_demo.smooth:for_i" in result.stdout and f"break at line {BREAK_LINE}" in result.stdout


@pytest.mark.parametrize(
    ("target", "fragment"),
    [("no_such_module", "cannot import module 'no_such_module'"),
     ("signal_demo:nope", "has no attribute 'nope'"),
     ("signal_demo:", "malformed")],
)
def test_bad_targets_print_one_line_and_exit_2(project, target, fragment):
    result = approxkit_cli("sites", target, cwd=project)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and fragment in result.stderr
    assert "Traceback" not in result.stderr


def test_usage_errors_exit_2_in_one_line(project):
    result = approxkit_cli("sites", cwd=project)
    assert result.returncode == 2 and result.stderr.count("\n") == 1
