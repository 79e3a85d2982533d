"""Bad command lines: one line on stderr naming the bad value, exit 2, never a traceback, and
never a change to a file the command was asked to read (real CLI, subprocesses)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
WORKLOAD = "approxkit.examples.montecarlo:workload"
FLEET = ["verify", "robotics.workloads:fleet", "--config", "{}"]

CASES = {
    "profile --sites malformed": (["profile", WORKLOAD, "--sites", "malformed"], "'malformed'"),
    "profile --levels ''": (["profile", WORKLOAD, "--levels", ""], "--levels '' names nothing"),
    "profile --levels ','": (["profile", WORKLOAD, "--levels", ","], "--levels ',' names nothing"),
    "profile --db under /proc": (["profile", WORKLOAD, "--db", "/proc/no/such/db.sqlite"],
                                 "cannot be created"),
    "report of an empty file": (["report", "{empty}"], "holds no study"),
    "profile --json in /proc": (["profile", WORKLOAD, "--json", "/proc/no/such/study.json"],
                                "cannot be written"),
    "profile --csv under a file": (["profile", WORKLOAD, "--csv", "{empty}/rows.csv"],
                                   "cannot be written"),
    "profile --plot at a folder": (["profile", WORKLOAD, "--plot", "."], "is a folder"),
    "report --json in /proc": (["report", "{empty}", "--json", "/proc/no/study.json"],
                               "cannot be written"),
    "energy --csv in /proc": (["energy", "--csv", "/proc/no/energy.csv"], "cannot be written"),
    "verify --json under a file": ([*FLEET, "--json", "{empty}/report.json"], "cannot be written"),
    "verify --scenarios 0": ([*FLEET, "--scenarios", "0"], "--scenarios 0 is not allowed"),
    "verify --robots 500": ([*FLEET, "--scenarios", "1", "--robots", "500"],
                            "--robots 500 is more than the warehouse scene holds"),
    "verify --robots 0": ([*FLEET, "--scenarios", "1", "--robots", "0"], "fleet sizes of 1 or more"),
    "verify --max-listed -1": ([*FLEET, "--max-listed", "-1"], "--max-listed -1 is not allowed"),
    "verify --scene without --scenarios": ([*FLEET, "--scene", "room"],
                                           "--scene is only used with --scenarios N"),
    "verify --robots without --scenarios": ([*FLEET, "--robots", "2"],
                                            "--robots is only used with --scenarios N"),
    "verify --seed without --scenarios": ([*FLEET, "--seed", "3"],
                                          "--seed is only used with --scenarios N"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_exit_2(case, tmp_path):
    args, message = CASES[case]
    empty = tmp_path / "empty.sqlite"
    empty.write_bytes(b"")
    args = [a.replace("{empty}", str(empty)) for a in args]
    env = dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS="200")
    env.pop("APPROXKIT_DEBUG", None)
    done = subprocess.run([sys.executable, "-m", "approxkit", *args], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path, env=env)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert message in lines[0]
    assert empty.read_bytes() == b""  # never written, whatever the command
