"""`approxkit energy` through a real subprocess: JSON, table, probe, exit codes."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

import energy

_SCRIPT = Path(sys.executable).with_name("approxkit")
_CMD = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "approxkit"]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*_CMD, "energy", *args], capture_output=True, text=True, timeout=120)


def test_json_lists_every_backend_and_the_choice() -> None:
    done = run("--json")
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert [m["name"] for m in out["meters"]] == ["powercap", "pyrapl", "model", "none"]
    assert all(m["reason"] for m in out["meters"])
    assert out["auto"] == energy.auto().name
    assert "probe" not in out


def test_probe_measures_a_busy_loop_and_labels_it() -> None:
    done = run("--json", "--probe", "--cpu-watts", "10")
    assert done.returncode == 0, done.stderr
    probe = json.loads(done.stdout)["probe"]
    assert probe["joules"] > 0 and probe["watts"] > 0 and probe["repeats"] == 3
    if probe["meter"] == "model":
        assert probe["estimated"] is True
        assert probe["source"] == "estimated: model, 10.0 W per hardware thread (user-given)"
        assert probe["joules"] == pytest.approx(probe["cpu_seconds"] * 10.0)
    else:
        assert probe["source"].startswith("measured:")


def test_table_shows_backends_reasons_and_the_pick() -> None:
    done = run("--probe")
    assert done.returncode == 0, done.stderr
    for needed in ("powercap", "pyrapl", "model", "none", "picked", "auto() picks", "source:"):
        assert needed in done.stdout
    if energy.auto().name == "model":
        assert "source: estimated" in done.stdout


def test_bad_cpu_watts_is_one_line_and_exit_2() -> None:
    done = run("--cpu-watts", "-1")
    assert done.returncode == 2
    assert done.stdout == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "-1" in lines[0] and "> 0" in lines[0]


def test_non_number_cpu_watts_is_a_usage_error() -> None:
    done = run("--cpu-watts", "lots")
    assert done.returncode == 2 and "lots" in done.stderr and "Traceback" not in done.stderr


def test_csv_appends_one_row_per_probe_window(tmp_path: Path) -> None:
    log = tmp_path / "energy.csv"
    for _ in range(2):
        done = run("--csv", str(log), "--cpu-watts", "10")
        assert done.returncode == 0, done.stderr
        assert "source:" in done.stdout  # the table and the probe summary are still shown
    with log.open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 and log.read_text().count("timestamp,") == 1
    assert all(r["name"].startswith("busy loop of ") and float(r["seconds"]) > 0 for r in rows)
    if rows[0]["meter"] == "model":
        assert all(float(r["joules"]) == pytest.approx(10.0 * float(r["cpu_seconds"])) for r in rows)


def test_csv_to_stdout_prints_only_the_log() -> None:
    done = run("--csv", "-")
    assert done.returncode == 0, done.stderr
    header, *rows = done.stdout.strip().splitlines()
    assert header.split(",") == list(energy.log.COLUMNS) and len(rows) == 3


def test_csv_of_a_file_that_is_not_an_energy_log_is_exit_2_and_leaves_it_untouched(
        tmp_path: Path) -> None:
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    done = run("--csv", str(other))
    assert done.returncode == 2 and len(done.stderr.splitlines()) == 1
    assert f"{other} is not an energy log" in done.stderr and "Traceback" not in done.stderr
    assert other.read_text() == "a,b\n1,2\n"
