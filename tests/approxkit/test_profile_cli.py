"""``approxkit profile`` and ``approxkit report`` through the real CLI in subprocesses."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FAST = ["--repeat", "2", "--min-window", "0.002", "--no-progress"]


def cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "approxkit", *args], capture_output=True, text=True,
        timeout=timeout, cwd=ROOT, env=_env(),
    )


def _env() -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS="200")
    env.pop("APPROXKIT_DEBUG", None)
    return env


def evaluations(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(db, timeout=5) as con:
            return int(con.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0])
    except sqlite3.OperationalError:  # tables not created yet
        return 0


def test_profile_then_report_end_to_end(tmp_path: Path) -> None:
    db, out, png = tmp_path / "s.sqlite", tmp_path / "s.json", tmp_path / "s.png"
    run = cli("profile", "approxkit.examples.montecarlo:workload",
              "--levels", "modulo:0.5,modulo:0.88", "--max-error", "0.05", "--db", str(db),
              "--json", str(out), "--plot", str(png), *FAST)
    assert run.returncode == 0, run.stderr
    assert "modulo:0.5" in run.stdout and "modulo:0.88" in run.stdout
    assert "recommended under max error 0.05" in run.stdout
    assert "estimated: model" in run.stdout or "energy: not measured" in run.stdout
    data = json.loads(out.read_text())
    assert data["schema"] == "approxkit.study" and data["schema_version"] == 1
    assert [v["label"] for v in data["versions"]] == [
        "approxkit.examples.montecarlo.integrate:samples=modulo:0.5",
        "approxkit.examples.montecarlo.integrate:samples=modulo:0.88",
    ]
    for v in data["versions"]:
        assert v["train"]["n_cases"] == 6 and v["test"]["n_cases"] == 6
        assert v["test"]["n_timed"] == 6 and v["test"]["speedup"] is not None  # every case timed
    assert data["study"]["complete"] and data["study"]["meter"]["source"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    again_json, again_png = tmp_path / "r.json", tmp_path / "r.png"
    report = cli("report", str(db), "--json", str(again_json), "--plot", str(again_png))
    assert report.returncode == 0, report.stderr
    assert json.loads(again_json.read_text()) == data
    assert again_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_profile_with_workers_shows_rejections_with_evidence(tmp_path: Path) -> None:
    db, out = tmp_path / "f.sqlite", tmp_path / "f.json"
    run = cli("profile", "tests.approxkit.workloads_fixture:fragile_workload", "--jobs", "2",
              "--levels", "modulo:0.2,modulo:0.6", "--meter", "none", "--objective", "time",
              "--db", str(db), "--json", str(out), *FAST)
    assert run.returncode == 0, run.stderr
    assert "REJECTED at_most_half: rate 0.6 > 0.5" in run.stdout
    versions = {v["label"].rpartition("=")[2]: v for v in json.loads(out.read_text())["versions"]}
    assert versions["modulo:0.6"]["rejected"] and not versions["modulo:0.6"]["on_front"]
    assert versions["modulo:0.6"]["train"]["fallbacks"] == 3
    assert not versions["modulo:0.2"]["rejected"]
    assert versions["modulo:0.2"]["train"]["energy_saving"] is None  # time-only meter


MC = "approxkit.examples.montecarlo"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["profile", "no_such_module:workload"], "cannot import module 'no_such_module'"),
        (["profile", f"{MC}:run"], "not an approxkit Workload"),
        (["profile", f"{MC}:workload", "--levels", "bits:4"], "takes the levels bits:4"),
        (["profile", f"{MC}:workload", "--sites", f"{MC}.integrate:samples", "--levels", "bits:4"],
         "cannot be applied to loop site"),
        (["profile", f"{MC}:workload", "--sites", f"{MC}.integrate:nope"], "unknown site id"),
        (["profile", f"{MC}:workload", "--meter", "abacus"], "unknown meter 'abacus'"),
        (["profile", f"{MC}:workload", "--repeat", "0"], "repeats 0"),
        # a value starting with '-' is the option's value, refused by its own check
        (["profile", f"{MC}:workload", "--budget", "-5m"],
         "budget '-5m' is not allowed; allowed: a number of versions (e.g. 200) or a time"),
        (["report", "{tmp}/missing.sqlite"], "does not exist"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: list[str], message: str, tmp_path: Path) -> None:
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if args[0] == "profile":
        args = [args[0], *FAST, *args[1:], "--db", str(tmp_path / "x.sqlite")]
    run = cli(*args)
    assert run.returncode == 2
    assert message in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and "Traceback" not in run.stderr


def test_corrupt_store_is_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.sqlite"
    bad.write_bytes(b"\x00garbage" * 500)
    for args in (["report", str(bad)],
                 ["profile", "approxkit.examples.montecarlo:workload", "--db", str(bad)]):
        run = cli(*args)
        assert run.returncode == 2 and "not a usable approxkit results store" in run.stderr


def test_ctrl_c_keeps_what_is_measured_and_a_rerun_resumes(tmp_path: Path) -> None:
    db = tmp_path / "i.sqlite"
    args = ["profile", "tests.approxkit.workloads_fixture:slow", "--levels", "modulo:0.2,modulo:0.6",
            "--min-share", "0", "--db", str(db), "--meter", "model", "--repeat", "2", "--min-window", "0.001"]
    child = subprocess.Popen(
        [sys.executable, "-m", "approxkit", *args], cwd=ROOT, env=_env(),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    deadline = time.monotonic() + 60
    while evaluations(db) < 2 and time.monotonic() < deadline and child.poll() is None:
        time.sleep(0.05)
    assert child.poll() is None, "the study finished before it could be interrupted"
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=60)
    assert child.returncode == 130, stderr
    kept = evaluations(db)
    assert 2 <= kept < 8
    assert "rerun the same command" in stderr and str(db) in stderr
    assert "Traceback" not in stderr
    shown = cli("report", str(db))  # docs/profiling.md: an interrupted study is shown as such
    assert shown.returncode == 0 and "(incomplete)" in shown.stdout, shown.stderr

    rerun = cli(*args, "--no-progress")
    assert rerun.returncode == 0, rerun.stderr
    assert f"resumed: {kept} evaluations were read from the store" in rerun.stdout
    assert evaluations(db) == 8  # (2 levels + exact)^2 - 1 versions, each stored once
