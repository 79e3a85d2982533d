"""Benchmark results go through one JSON shape, and docs/benchmarks.md is generated from it."""

import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


results, render_docs = load("results"), load("render_docs")


def test_interleaved_rotates_the_order_and_keeps_every_run():
    calls = []
    runs = results.interleaved({n: (lambda n=n: calls.append(n)) for n in "abc"}, runs=3)
    assert calls == ["a", "b", "c", "b", "c", "a", "c", "a", "b"]
    assert {n: len(s) for n, s in runs.items()} == {"a": 3, "b": 3, "c": 3}


def test_a_spread_needs_three_runs_and_ratios_pair_runs():
    with pytest.raises(ValueError, match="at least 3 runs, got 2"):
        results.spread([1.0, 2.0])
    assert results.ratio([2.0, 6.0, 3.0], [1.0, 2.0, 3.0]) == {
        "median": 2.0, "min": 1.0, "max": 3.0, "runs": 3}


def test_recorded_rows_render_between_markers_and_prose_stays(tmp_path, monkeypatch):
    monkeypatch.setattr(results, "RESULTS", tmp_path)
    path = results.record("demo", [
        {"planner": "tuned", "ms": results.spread([0.0108, 0.0110, 0.0120]), "n": 1200},
        {"planner": "peer", "ms": results.spread([0.02, 0.02, 0.02]), "n": 1200},
    ], {"formats": {"ms": ".4f"}, "command": "python benchmarks/demo.py"})
    stored = json.loads(path.read_text())
    assert stored["command"] == "python benchmarks/demo.py" and stored["rows"][1]["n"] == 1200
    doc = "intro\n<!-- results: demo -->\nstale\n<!-- /results -->\nafter\n"
    out = render_docs.render(doc, tmp_path)
    lines = out.splitlines()
    assert lines[0] == "intro" and lines[-1] == "after"
    assert lines[2:6] == ["| planner | ms | n |", "|---|---|---|",
                          "| tuned | 0.0110 (0.0108–0.0120) | 1,200 |", "| peer | 0.0200 | 1,200 |"]
    assert "`python benchmarks/demo.py`" in out and "median (min–max) of 3 interleaved runs" in out
    assert render_docs.render(out, tmp_path) == out


def test_a_marker_without_results_is_an_error(tmp_path):
    with pytest.raises(SystemExit, match="no results file .*missing.json"):
        render_docs.render("<!-- results: missing -->\n<!-- /results -->", tmp_path)


def test_docs_results_tables_are_what_the_json_says():
    assert ROOT / "docs" / "benchmarks.md" in render_docs.DOCS
    stale = [str(doc.relative_to(ROOT)) for doc, _ in render_docs.stale()]
    assert not stale, f"stale results tables in {stale}: run benchmarks/render_docs.py"
