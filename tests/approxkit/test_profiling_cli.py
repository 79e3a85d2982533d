"""A new user's session, through the real CLI in subprocesses, in a folder of their own.

The k-means step and the numpy blur of `approxkit.examples` are copied into a temporary folder
as ``kmeans.py`` and ``blur.py`` and profiled from there, by module name and by file path.
"""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

import approxkit.examples

EXAMPLES = Path(approxkit.examples.__file__).parent
FAST = ["--repeat", "1", "--min-window", "0.001", "--no-progress"]


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "APPROXKIT_DEBUG")}
    return subprocess.run([sys.executable, "-m", "approxkit", *args], cwd=cwd,
                          env={**env, "COLUMNS": "200"}, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("user")
    for name in ("kmeans", "blur"):
        shutil.copy(EXAMPLES / f"{name}.py", path / f"{name}.py")
    return path


def test_hotspots_shows_shares_counts_and_a_site_that_never_ran(folder: Path) -> None:
    run = cli("hotspots", "kmeans:workload", "--json", "h.json", "--meter", "none", cwd=folder)
    assert run.returncode == 0, run.stderr
    assert "instrumentation overhead" in run.stdout and "never ran" in run.stdout
    data = json.loads((folder / "h.json").read_text())
    sites = {s["site"]: s for s in data["sites"]}
    point_loop = sites["kmeans.kmeans_step:for_i"]
    assert point_loop["iterations"] == 4 * 4 * 300 and point_loop["entries"] == 16  # 4 cases x 4 steps
    assert point_loop["trips"] == {"300": 16}
    assert data["sites"][0]["site"] == "kmeans.kmeans_step:for_i"  # the largest share first
    assert not sites["kmeans.kmeans_step:for_e"]["ran"] and data["sites"][-1]["site"].endswith("for_e")
    # entered once per step, its body never ran: no time, so no joules either
    (row,) = [line for line in run.stdout.splitlines() if "kmeans.kmeans_step:for_e" in line]
    assert [cell.strip() for cell in row.split("│")[2:7]] == ["loop", "never ran", "-", "16", "0"]


def test_profile_a_file_leaves_out_what_does_not_matter_and_recommends_on_train(folder: Path) -> None:
    # the share threshold well away from the small loops' ~1 %, so that a loaded machine's
    # timing cannot lift one of them over it (for_i takes ~98 %)
    run = cli("profile", "./kmeans.py:workload", "--levels", "modulo:0.5,modulo:0.75",
              "--max-error", "0.2", "--min-share", "0.25", "--db", "k.sqlite", "--csv", "k.csv",
              *FAST, cwd=folder)
    assert run.returncode == 0, run.stderr
    out = run.stdout
    assert ("exploring 1 site (those the workload names, or taking >= 25 % of the exact run's "
            "time): kmeans.kmeans_step:for_i") in out
    assert "left out: " in out and "kmeans.kmeans_step:for_e (never ran)" in out
    assert "grid search: 2 versions, estimated" in out
    assert re.search(r"constraint checks not included; (longer if the machine gets busier|at this "
                     r"machine's load: \d+\.\dx wall time per CPU second)\)", out), out
    assert "recommended under max error 0.2 (chosen on the 4 train cases)" in out
    assert "; train: speedup" in out and "; test (4 cases): speedup" in out
    rows = list(csv.DictReader((folder / "k.csv").open()))
    assert [(r["version"].rpartition("=")[2], r["split"]) for r in rows] == [
        ("modulo:0.5", "train"), ("modulo:0.5", "test"), ("modulo:0.75", "train"), ("modulo:0.75", "test")]
    assert sum(int(r["recommended"]) for r in rows) in (0, 2)  # one version: both its rows
    report = cli("report", "k.sqlite", "--csv", "r.csv", cwd=folder)
    assert report.returncode == 0, report.stderr
    assert (folder / "r.csv").read_text() == (folder / "k.csv").read_text()
    same = cli("compare", "k.sqlite", "k.sqlite", "--json", "c.json", cwd=folder)
    assert same.returncode == 0, same.stderr
    matches = json.loads((folder / "c.json").read_text())["matches"]
    assert len(matches) == 4 and all(m["speedup"]["delta"] == 0 for m in matches)
    assert all(m["mean_error"]["delta"] == 0 for m in matches)


def test_compare_shows_every_difference_with_its_whole_interval_and_says_a_study_is_incomplete(
        folder: Path) -> None:
    run = cli("profile", "blur:workload", "--sites", "blur.blur:for_dx,blur.blur:for_dy",
              "--levels", "modulo:0.5", "--strategy", "grid", "--repeat", "2", "--min-window", "0.001",
              "--meter", "model", "--no-progress", "--db", "two.sqlite", cwd=folder)
    assert run.returncode == 0, run.stderr
    with sqlite3.connect(folder / "two.sqlite") as db:  # as if the second run was interrupted
        db.execute("update studies set finished = null")
    same = cli("compare", "two.sqlite", "two.sqlite", "--json", "two.json", cwd=folder)
    assert same.returncode == 0, same.stderr
    matches = json.loads((folder / "two.json").read_text())["matches"]
    assert len(matches) == 6  # 3 versions x train and test
    assert "(blur:workload): 3 versions matched" in same.stdout  # versions, not their rows
    for m in matches:
        for key, scale in (("speedup", 1.0), ("energy_saving", 100.0)):
            low, high = m[key]["interval"]
            assert f"[{scale * low:+.2f}–{scale * high:+.2f}]" in same.stdout, (key, same.stdout)
    assert "study A (1) is incomplete" in same.stdout and "study B (1) is incomplete" in same.stdout


def test_profile_notes_a_level_that_skips_nothing_and_without_a_bound_recommends_nothing(
        folder: Path) -> None:
    run = cli("profile", "blur:workload", "--levels", "modulo:0.125,modulo:0.5", "--db", "b.sqlite",
              "--meter", "none", *FAST, cwd=folder)
    assert run.returncode == 0, run.stderr
    assert "levels that cannot pay" in run.stdout
    assert "for_dx=modulo:0.125: skips nothing at trip count 7; try modulo:0.125:global" in run.stdout
    assert "no version is recommended: no error bound was given; give --max-error" in run.stdout
    # energy was asked for, but a time-only meter measures no joules: the legend says so
    assert "★ recommended (objective time: no energy measured, no max error, max failed 0 %)" \
        in run.stdout


def test_a_grid_above_the_budget_switches_to_greedy_and_says_so(folder: Path) -> None:
    # --min-share 0: which sites pass the share threshold is timing, so the grid's size would be
    run = cli("profile", "kmeans:workload", "--budget", "3", "--db", "g.sqlite", "--meter", "none",
              "--max-error", "0.2", "--min-share", "0", *FAST, cwd=folder)
    assert run.returncode == 0, run.stderr
    grid = re.search(r"the grid has (\d+) versions \(estimated", run.stdout)
    assert grid and int(grid[1]) > 3, run.stdout
    assert "above the budget of 3 versions: searching greedily instead" in run.stdout
    assert "the search stopped at its budget of 3 versions" in run.stdout


@pytest.mark.parametrize(("args", "fragment"), [
    (["profile", "kmeans:workload", "--budget", "abc"], "budget 'abc' is not allowed"),
    (["profile", "kmeans:workload", "--budget", "0"], "budget '0' is not allowed"),
    (["profile", "kmeans:workload", "--budget", "0s"], "budget '0s' is not allowed"),
    (["profile", "kmeans:workload", "--min-share", "1.5"], "min share 1.5 is not allowed"),
    (["profile", "kmeans:workload", "--min-share", "-0.1"], "min share -0.1 is not allowed"),
    (["profile", "kmeans:workload", "--min-share", "x"], "invalid float value: 'x'"),
    (["profile", "kmeans:workload", "--strategy", "annealing"], "invalid choice: 'annealing'"),
    (["profile", "kmeans:workload", "--max-error", "-1"], "max error -1.0 is not allowed"),
    (["profile", "kmeans:workload", "--max-error", "inf"], "max error inf is not allowed"),
    (["hotspots", "kmeans:workload", "--meter", "abacus"], "unknown meter 'abacus'"),
    (["hotspots", "kmeans:workload", "--cases", "all"], "invalid choice: 'all'"),
    (["hotspots", "kmeans"], "malformed; expected 'module:attribute' naming an ak.Workload, e.g. 'kmeans:workload'"),
    (["profile", "./kmeans.py"], "e.g. './kmeans.py:workload'"),
    (["compare", "missing.sqlite", "missing.sqlite"], "does not exist"),
    (["compare", "kmeans.py", "kmeans.py"], "not a usable approxkit results store"),
    (["compare", "k.sqlite", "k.sqlite", "--study-a", "99"], "has no study 99"),
    (["compare", "k.sqlite"], "the following arguments are required: DB_B"),
    (["report", "k.sqlite", "--csv"], "expected one argument"),
])
def test_bad_new_options_are_one_line_and_exit_2(folder: Path, args: list[str], fragment: str) -> None:
    if "k.sqlite" in args and not (folder / "k.sqlite").exists():
        pytest.skip("needs the store of test_profile_a_file_...")
    run = cli(*args, cwd=folder)
    assert run.returncode == 2, (run.stdout, run.stderr)
    assert run.stderr.count("\n") == 1 and "Traceback" not in run.stderr
    assert fragment in run.stderr
