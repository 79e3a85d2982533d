"""The SQLite study store: per-version commits, resume, re-rendering, bad files."""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import Any

import pytest

import approxkit as ak
from approxkit.explore import ProgressEvent, explore, load_study
from approxkit.explore.errors import StoreError
from approxkit.explore.model import Study
from approxkit.render.jsonfmt import study_to_dict
from tests.approxkit import workloads_fixture as fx

FAST: dict[str, Any] = {"repeats": 2, "min_window_s": 1e-4, "levels": fx.LEVELS, "max_error": 0.31}


def deterministic(study: Study) -> list[tuple[object, ...]]:
    """What does not depend on timing noise: configs, counted energy, errors, decisions."""
    return [(v.config, v.energy_saving, v.mean_error, v.on_front, v.recommended)
            for v in study.versions]


def count(db: Path, table: str) -> int:
    with sqlite3.connect(db) as con:
        return int(con.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0])


def test_rerun_resumes_without_running_the_workload(tmp_path: Path) -> None:
    db = tmp_path / "r.sqlite"
    first = explore(fx.counting, store=db, meter=fx.CountingMeter(), **FAST)
    assert first.complete and first.resumed == 0 and count(db, "evaluations") == 15
    work_before = fx.WORK[0]
    again = explore(fx.counting, store=db, meter=fx.CountingMeter(), **FAST)
    assert fx.WORK[0] == work_before  # nothing was run: every version came from the store
    assert again.resumed == 15 and count(db, "evaluations") == 15 and count(db, "studies") == 1
    assert study_to_dict(again)["versions"] == study_to_dict(first)["versions"]
    # the same stored samples and the same seed: the same metrics, confidence intervals included
    assert [v.metrics for v in again.versions] == [v.metrics for v in first.versions]


def test_interrupted_study_keeps_finished_versions_and_resumes(tmp_path: Path) -> None:
    db = tmp_path / "i.sqlite"

    def stop_after_four(event: ProgressEvent) -> None:
        if event.finished and event.done == 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        explore(fx.counting, store=db, meter=fx.CountingMeter(), progress=stop_after_four, **FAST)
    assert count(db, "evaluations") == 4
    with sqlite3.connect(db) as con:
        assert con.execute("SELECT finished FROM studies").fetchone()[0] is None
    partial = load_study(db)
    assert len(partial.versions) == 4 and not partial.complete
    resumed = explore(fx.counting, store=db, meter=fx.CountingMeter(), **FAST)
    assert resumed.resumed == 4 and len(resumed.versions) == 15 and resumed.complete
    assert count(db, "evaluations") == 15
    fresh = explore(fx.counting, meter=fx.CountingMeter(), **FAST)  # no store, never interrupted
    assert deterministic(resumed) == deterministic(fresh)


def test_stored_study_rerenders_exactly(tmp_path: Path) -> None:
    db = tmp_path / "s.sqlite"
    study = explore(fx.fragile_workload, store=db, meter=fx.CountingMeter(), repeats=2,
                    min_window_s=1e-4, levels=["modulo:0.2", "modulo:0.8"])
    assert study_to_dict(load_study(db)) == study_to_dict(study)
    assert count(db, "verdicts") == 2 and count(db, "outcomes") == 2 * 3
    assert count(db, "measurements") == 2 * 3 * 2 * 1  # 0.8 raises: only 0.2 is timed (3 cases)


def test_a_different_study_gets_its_own_record(tmp_path: Path) -> None:
    db = tmp_path / "d.sqlite"
    explore(fx.counting, store=db, meter=fx.CountingMeter(), **FAST)
    other = explore(fx.counting, store=db, meter=fx.CountingMeter(), **{**FAST, "repeats": 3})
    assert other.resumed == 0 and count(db, "studies") == 2
    assert load_study(db).id == other.id  # the most recent by default
    with pytest.raises(StoreError, match=f"^results store '{db}' has no study 9; allowed: 1, 2$"):
        load_study(db, 9)


def test_a_file_that_is_not_sqlite_is_a_store_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.sqlite"
    bad.write_bytes(b"this is not a database" * 100)
    with pytest.raises(StoreError, match=f"^'{bad}' is not a usable approxkit results store "
                                         r"\(.+\); move it away or pass another --db PATH$"):
        load_study(bad)
    with pytest.raises(StoreError, match="bad.sqlite"):
        explore(fx.counting, store=bad, meter=fx.CountingMeter(), **FAST)


def test_a_foreign_sqlite_file_is_a_store_error(tmp_path: Path) -> None:
    foreign = tmp_path / "foreign.sqlite"
    with sqlite3.connect(foreign) as con:
        con.execute("CREATE TABLE customers (id INTEGER)")
        con.execute("CREATE TABLE orders (id INTEGER)")
    with pytest.raises(StoreError, match=f"^'{foreign}' is an SQLite file but not an approxkit results "
                                         r"store \(tables: customers, orders\); pass another --db PATH$"):
        load_study(foreign)


def test_a_store_of_another_schema_version_is_refused(tmp_path: Path) -> None:
    db = tmp_path / "v.sqlite"
    explore(fx.counting, store=db, meter=fx.CountingMeter(), **FAST)
    with sqlite3.connect(db) as con:
        con.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    with pytest.raises(StoreError, match=f"^results store '{db}' has schema version '99'; "
                                         "this approxkit reads version 1$"):
        load_study(db)


def test_reporting_a_missing_or_empty_store_is_a_store_error(tmp_path: Path) -> None:
    with pytest.raises(StoreError, match=f"^results store '{tmp_path / 'missing.sqlite'}' does not exist$"):
        load_study(tmp_path / "missing.sqlite")
    from approxkit.explore.store import Store

    Store(tmp_path / "empty.sqlite").close()
    with pytest.raises(StoreError, match=f"^results store '{tmp_path / 'empty.sqlite'}' holds no study yet$"):
        load_study(tmp_path / "empty.sqlite")
    zero = tmp_path / "zero.sqlite"
    zero.write_bytes(b"")  # SQLite reads an empty file as an empty database: read, not written
    with pytest.raises(StoreError, match=f"^results store '{zero}' holds no study yet$"):
        load_study(zero)
    assert zero.read_bytes() == b""


CHECKS = [0]


def counted_at_most_half(config: Any) -> Any:
    CHECKS[0] += 1
    return fx.at_most_half(config)


guarded = ak.Workload("guarded", run=fx.fragile, cases=[300, 600], quality=fx.relative_shortfall,
                      constraints=(counted_at_most_half,), sites=[fx.SITE_STEPS])


def test_a_resumed_study_keeps_its_safety_verdicts_without_rechecking(tmp_path: Path) -> None:
    db = tmp_path / "v.sqlite"
    levels = ["modulo:0.2", "modulo:0.6"]
    before = CHECKS[0]
    first = explore(guarded, store=db, meter=fx.CountingMeter(), repeats=2, min_window_s=1e-4,
                    levels=levels)
    rejected = {v.label: v.rejected for v in first.versions}
    assert rejected == {f"{fx.SITE_STEPS}=modulo:0.2": False, f"{fx.SITE_STEPS}=modulo:0.6": True}
    assert CHECKS[0] == before + 2
    again = explore(guarded, store=db, meter=fx.CountingMeter(), repeats=2, min_window_s=1e-4,
                    levels=levels)
    assert again.resumed > 0 and CHECKS[0] == before + 2  # the verdicts came from the store
    assert {v.label: v.rejected for v in again.versions} == rejected
    assert [v.verdicts for v in again.versions] == [v.verdicts for v in first.versions]
    assert {v.label: v.rejected for v in load_study(db).versions} == rejected


SPLIT = ak.Workload("split", run=fx.compute, cases=[3000], train=[1000, 2000],
                    quality=fx.relative_shortfall, sites=[fx.SITE_A, fx.SITE_B])


@pytest.mark.parametrize("report_on", ["all", "front"])
def test_progress_pairs_every_evaluation_and_a_rerun_reports_each_reused(tmp_path: Path,
                                                                         report_on: str) -> None:
    """Train cases drive the search, then the test cases measure every version ("all") or the
    front and the recommended one ("front"); each evaluation is announced and then reported
    done, and a rerun from the store reports the same evaluations, each reused."""
    settings: dict[str, Any] = {"levels": ["modulo:0.5"], "meter": fx.CountingMeter(), "max_error": 0.3,
                                "store": tmp_path / "p.sqlite", "report_on": report_on, "repeats": 2,
                                "min_window_s": 1e-4}
    runs = []
    for _ in range(2):
        events: list[ProgressEvent] = []
        runs.append((explore(SPLIT, progress=events.append, **settings), events))
    (first, events), (again, reran) = runs
    tested = [v.label for v in first.versions if v.test is not None]
    assert tested == [v.label for v in first.versions if report_on == "all" or v.on_front or v.recommended]
    assert 0 < len(tested) <= len(first.versions) == 3
    evaluations = [(v.label, "train") for v in first.versions] + [(label, "test") for label in tested]
    *pairs, last = events
    assert [(e.label, e.split) for e in pairs[0::2]] == evaluations == [(e.label, e.split) for e in pairs[1::2]]
    assert [(e.done, e.finished) for e in pairs] == [((i + 1) // 2, i % 2 == 1) for i in range(len(pairs))]
    per_split = 2 if report_on == "all" else 1
    assert {e.total for e in pairs if e.split == "train"} == {3 * per_split}
    assert {e.total for e in pairs if e.split == "test"} == {3 + len(tested)}
    assert (last.label, last.split, last.finished, last.done, last.total) == (
        "done", "test", True, len(evaluations), len(evaluations))
    assert not any(e.reused for e in events)
    assert [(e.label, e.split, e.done, e.total, e.finished) for e in reran] == [
        (e.label, e.split, e.done, e.total, e.finished) for e in events]
    assert all(e.reused for e in reran[:-1]) and again.resumed == len(evaluations)
    assert deterministic(again) == deterministic(first)
    assert [v.test is not None for v in again.versions] == [v.test is not None for v in first.versions]


def test_a_budget_of_seconds_stops_the_search_and_says_after_how_many_versions() -> None:
    study = explore(fx.slow, strategy="grid", budget="1s", meter=fx.CountingMeter(), **FAST)
    assert 1 <= len(study.versions) < 15  # each version runs the 20 ms workload dozens of times
    assert study.stopped == f"the search stopped at its budget of 1 s after {len(study.versions)} versions"


def test_a_store_path_that_is_a_folder_or_cannot_be_made_is_a_store_error(tmp_path: Path) -> None:
    from approxkit.explore.store import Store

    (tmp_path / "folder").mkdir()
    with pytest.raises(StoreError, match=r"'.*folder' is a directory, not a file$"):
        Store(tmp_path / "folder")
    (tmp_path / "plain").write_text("a file")
    with pytest.raises(StoreError, match=r"'.*plain/r.sqlite' cannot be created: [A-Z][^;]+; "
                                         r"pass another --db PATH$"):
        Store(tmp_path / "plain" / "r.sqlite")


def test_reading_a_store_changes_nothing_in_it(tmp_path: Path) -> None:
    db = tmp_path / "r.sqlite"
    study = explore(fx.counting, store=db, meter=fx.CountingMeter(), **FAST)
    before = db.read_bytes()
    assert study_to_dict(load_study(db)) == study_to_dict(study)
    assert study_to_dict(load_study(db, study.id)) == study_to_dict(study)
    assert db.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["r.sqlite"]


def test_a_store_in_new_folders_is_created_and_dated(tmp_path: Path) -> None:
    from datetime import UTC, datetime

    db = tmp_path / "new" / "deeper" / "r.sqlite"
    start = datetime.now(UTC).replace(microsecond=0)
    study = explore(fx.counting, store=db, meter=fx.CountingMeter(), **{**FAST, "levels": ["modulo:0.5"]})
    stored = load_study(db)
    created, finished = datetime.fromisoformat(stored.created), datetime.fromisoformat(stored.finished)
    assert start <= created <= finished <= datetime.now(UTC)
    assert (stored.created, stored.finished) == (study.created, study.finished)


def fraction_evidence(config: Any) -> Any:
    from fractions import Fraction

    return ak.Verdict(True, {"share": Fraction(1, 3)})


def test_evidence_that_json_cannot_hold_is_stored_as_its_text(tmp_path: Path) -> None:
    workload = ak.Workload("evidence", run=fx.fragile, cases=[300], quality=fx.relative_shortfall,
                           constraints=(fraction_evidence,), sites=[fx.SITE_STEPS])
    db = tmp_path / "e.sqlite"
    explore(workload, store=db, meter=fx.CountingMeter(), repeats=2, min_window_s=1e-4, levels=["modulo:0.2"])
    (version,) = load_study(db).versions
    assert [(v.accepted, v.evidence) for v in version.verdicts] == [(True, {"share": "1/3"})]


def test_with_train_cases_the_budget_bounds_the_search_not_the_test_report() -> None:
    """The budget stops the search on the train cases; the versions found are then measured on
    the test cases all the same, and their constraints are judged once, not again per split."""
    checks = CHECKS[0]
    workload = ak.Workload("split_guarded", run=fx.fragile, cases=[900], train=[300, 600],
                           quality=fx.relative_shortfall, constraints=(counted_at_most_half,),
                           sites=[fx.SITE_STEPS])
    study = explore(workload, levels=["modulo:0.2", "modulo:0.4", "modulo:0.6"], budget="2",
                    meter=fx.CountingMeter(), repeats=2, min_window_s=1e-4)
    assert study.stopped == "the search stopped at its budget of 2 versions"
    assert len(study.versions) == 2 and all(v.test is not None for v in study.versions)
    assert CHECKS[0] == checks + 2
    assert all(len(v.verdicts) == 1 for v in study.versions)


def test_a_corrupt_store_is_a_store_error_saying_what_sqlite_found(tmp_path: Path) -> None:
    db = tmp_path / "c.sqlite"
    explore(fx.counting, store=db, meter=fx.CountingMeter(), **{**FAST, "levels": ["modulo:0.5"]})
    con = sqlite3.connect(db)
    page_size = con.execute("PRAGMA page_size").fetchone()[0]
    (root,) = con.execute("SELECT rootpage FROM sqlite_master WHERE name = 'outcomes'").fetchone()
    con.close()
    data = bytearray(db.read_bytes())
    start = (root - 1) * page_size + 5  # the outcomes page's "cell content starts at" field
    data[start:start + 2] = (16).to_bytes(2, "big")
    db.write_bytes(bytes(data))
    with pytest.raises(StoreError, match=f"^results store '{db}' is corrupt: Page {root}: free space corruption$"):
        load_study(db)


def test_a_search_stopped_by_its_budget_reports_what_it_did_as_the_total() -> None:
    events: list[ProgressEvent] = []
    study = explore(fx.counting, strategy="grid", budget="4", meter=fx.CountingMeter(),
                    progress=events.append, **FAST)
    assert len(study.versions) == 4 and study.stopped
    assert (events[-1].label, events[-1].done, events[-1].total) == ("done", 4, 4)
    assert {e.total for e in events[:-1]} == {4}  # the grid's 15 versions, capped by the budget


def test_greedy_shows_its_estimate_as_an_upper_bound_until_the_test_cases_start() -> None:
    """Greedy stops well before its cap (the grid would be 15 versions): its progress total is
    "up to" that cap while it searches; the test cases' total is exact, and so is a grid's."""
    events: list[ProgressEvent] = []
    study = explore(SPLIT, strategy="greedy", progress=events.append, report_on="all", **FAST)
    train = [e for e in events if e.split == "train"]
    test = [e for e in events if e.split == "test"]
    assert train and test and all(e.bound for e in train) and not any(e.bound for e in test)
    assert len(study.versions) < train[-1].total
    assert (events[-1].done, events[-1].total) == (2 * len(study.versions),) * 2
    grid: list[ProgressEvent] = []
    explore(SPLIT, strategy="grid", progress=grid.append, **FAST)
    assert not any(e.bound for e in grid)
