"""`approxkit reproduce --quick` end to end in a subprocess: tables, cases, figures, store."""

import json
import os
import re
import sqlite3
import subprocess
import sys

import pytest

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction")
    result = subprocess.run([sys.executable, "-m", "approxkit", "reproduce", "--quick", "--out", str(out)],
                            capture_output=True, text=True, timeout=600,
                            env={**os.environ, "COLUMNS": "120"})
    assert result.returncode == 0, result.stderr[-2000:]
    (out / "stdout.txt").write_text(result.stdout)
    return out


def test_report_holds_both_tables_and_the_cases(reproduction):
    report = (reproduction / "report.md").read_text()
    for heading in ("## Table 1", "textbook A* on the warehouse", "tuned A* on the warehouse",
                    "## Table 2", "## The paper's two cases", "### Repair", "### Fleet-aware levels",
                    "## Where our numbers differ"):
        assert heading in report
    results = json.loads((reproduction / "results.json").read_text())
    textbook = next(t for t in results["table1"] if t["variant"] == "textbook")
    assert [row["rate"] for row in textbook["rows"]] == [0.2, 0.25, 0.33, 0.5, 0.6, 0.75, 0.8, 0.83, 0.85, 0.88]
    assert all(row["speedup"] is not None and row["work_ratio"] >= 1 for row in textbook["rows"])
    rates = {(row["variant"], row["scene"], row["rate"]) for row in results["table2"]}
    assert {(v, s, r) for v in ("textbook", "tuned") for s in ("warehouse", "room") for r in (0.6, 0.75, 0.8)} <= rates
    for row in results["table2"]:  # the verdict follows from the evidence
        assert row["accepted"] == (row["n_colliding"] == 0 and row["n_failed"] == 0)
    assert all(row["conflicts_after"] == 0 for row in results["controlled"])
    # the quick run's scenarios are seeded: its verdicts and counts are the same every time
    verdicts = {(r["variant"], r["scene"], r["rate"]): (r["n_scenarios"], r["n_colliding"], r["n_failed"])
                for r in results["table2"]}
    assert verdicts == {
        ("textbook", "warehouse", 0.6): (120, 0, 0), ("textbook", "warehouse", 0.75): (120, 0, 0),
        ("textbook", "warehouse", 0.8): (120, 0, 0), ("textbook", "room", 0.6): (30, 5, 0),
        ("textbook", "room", 0.75): (30, 7, 0), ("textbook", "room", 0.8): (30, 8, 0),
        ("tuned", "warehouse", 0.6): (120, 6, 90), ("tuned", "warehouse", 0.75): (120, 0, 120),
        ("tuned", "warehouse", 0.8): (120, 0, 120), ("tuned", "room", 0.6): (30, 6, 24),
        ("tuned", "room", 0.75): (30, 0, 30), ("tuned", "room", 0.8): (30, 0, 30),
    }
    assert [(r["scene"], r["n_scenarios"], r["conflicts_before"]) for r in results["controlled"]] == [
        ("paper scenes", 150, 7), ("paper scenes", 150, 9), ("paper scenes", 150, 11),
        ("large warehouse", 50, 4), ("large warehouse", 50, 4), ("large warehouse", 50, 4)]
    cases = {(c["case"], c["variant"], c["rate"]) for c in results["cases"]}
    assert ("paper-warehouse", "textbook", 0.75) in cases and ("paper-room", "textbook", 0.0) in cases


def test_energy_is_labelled_estimated_without_rapl(reproduction):
    results = json.loads((reproduction / "results.json").read_text())
    assert all(t["energy_source"].startswith(("estimated", "measured")) for t in results["table1"])
    if not os.path.exists("/sys/class/powercap/intel-rapl:0/energy_uj"):
        assert "estimated" in (reproduction / "report.md").read_text()


def test_figures_are_pngs_and_the_study_is_stored(reproduction):
    results = json.loads((reproduction / "results.json").read_text())
    assert {"speedup", "errors", "collisions", "paper-warehouse", "paper-room"} <= set(results["figures"])
    for name in results["figures"].values():
        data = (reproduction / name).read_bytes()
        assert data.startswith(PNG) and len(data) > 5000
    with sqlite3.connect(reproduction / "study.sqlite") as db:
        assert db.execute("SELECT COUNT(*) FROM studies").fetchone()[0] >= 4


def test_the_run_ends_with_where_everything_is_and_the_headlines(reproduction):
    lines = (reproduction / "stdout.txt").read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("Reproduction done in"))
    summary = "\n".join(lines[start:])
    results = json.loads((reproduction / "results.json").read_text())
    for name in ("report.md", "results.json", "study.sqlite", *results["figures"].values()):
        assert str(reproduction / name) in summary.replace("\n", "")
    heads = [line for line in lines[start:] if line.startswith("  - ")]
    assert [h.split(":")[0] for h in heads] == ["  - Speed", "  - Safety", "  - Controlled approximation",
                                                  "  - Fleet energy"]
    for raw in ("{'", "<GridMap", " object at 0x", "stage_seconds"):
        assert raw not in summary


def test_the_report_reads_without_reprs_or_negative_savings(reproduction):
    report = (reproduction / "report.md").read_text()
    assert "<GridMap" not in report and "{'" not in report
    assert report.index("**E_p**") < report.index("| E_p |")  # defined before its first use
    assert not re.search(r"\| -\d+ %", report)  # a loss reads "none, 1.6× exact"
    stages = report[report.index("## Stage times"):]
    results = json.loads((reproduction / "results.json").read_text())
    assert all(f"| {name} |" in stages for name in results["stage_seconds"])
    assert "Stage times (s)" not in report
    for row in results["table2"]:
        if row["n_failed"] == row["n_scenarios"]:
            assert (f"| {row['variant']} | {row['scene']} | {row['rate']} |" in report
                    and "could not plan" in report)
    assert "## Headline results" in report


def test_report_says_where_a_fleets_energy_goes(reproduction):
    report = (reproduction / "report.md").read_text()
    assert "## Where a fleet's energy goes" in report
    results = json.loads((reproduction / "results.json").read_text())
    runs = results["pipeline"]
    assert [r["robots"] for r in runs] == [50, 200, 1000]
    stages = ["cost matrix", "assignment solve", "planning", "conflict detection", "repair",
              "verification"]
    for run in runs:
        assert [s["name"] for s in run["stages"]] == stages
        assert run["exact_conflicts"] == 0 and run["approx_conflicts"] == 0
        assert f"### {run['robots']:,} robots" in report
    assert results["pipeline_safety"]["accepted"] and results["pipeline_safety"]["conflicts"] == 0
    assert "pipeline" in results["figures"]
    # every size's other test fleets (the quick run: 3 per size), each conflict-free after repair
    others = results["pipeline_fleets"]
    assert sorted(r["robots"] for r in others) == [50, 50, 200, 200, 1000, 1000]
    assert {r["seed"] for r in others}.isdisjoint(r["seed"] for r in runs)
    assert all(r["approx_conflicts"] == 0 for r in others)
    assert report.count("| **median** |") == 3 and "(median of 3 test fleets)" in report
