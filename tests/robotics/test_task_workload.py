"""The warehouse_fleet workload: seeded fleets, train apart from test, quality and safety."""

from __future__ import annotations

import pytest

import approxkit as ak
from robotics import OptionError, workloads
from robotics import task_workload as tw
from robotics.fleets.assign import CANDIDATES, ESTIMATE, GAP, VERIFY
from robotics.task_workload import FleetOutcome, TaskFleet, TaskSafety, fleet_quality


def test_the_workload_trains_and_tests_on_different_fleets_of_the_sizes_asked() -> None:
    w = workloads.warehouse_fleet
    assert w.sites == (GAP, ESTIMATE, VERIFY, CANDIDATES)
    test = {(c.map, c.robots) for c in w.cases}
    assert {(tw.WAREHOUSE, n) for n in (50, 200, 1000)} <= test
    assert {(tw.WAREHOUSE, n) for n in (50, 200, 1000)} <= {(c.map, c.robots)
                                                            for c in w.train_cases}
    assert not {c.seed for c in w.cases} & {c.seed for c in w.train_cases}
    assert all(c.robots <= tw.MOVINGAI_MAX_ROBOTS for c in w.cases if c.map == tw.MOVINGAI)


def test_the_500_warehouse_workload_trains_and_tests_on_that_map_alone() -> None:
    w, mixed = workloads.warehouse500_fleet, workloads.warehouse_fleet
    assert w.name == "warehouse500_fleet" and w.sites == mixed.sites
    for ours, theirs in ((w.cases, mixed.cases), (w.train_cases, mixed.train_cases)):
        assert {c.map for c in ours} == {tw.WAREHOUSE}
        assert list(ours) == [c for c in theirs if c.map == tw.WAREHOUSE]  # the same fleets
    safety = [c for c in w.constraints if isinstance(c, TaskSafety)]
    assert [s.fleets for s in safety] == [c.fleets for c in mixed.constraints]


def test_movingai_fleets_are_left_out_with_a_reason_where_the_data_is_absent(
        monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    monkeypatch.setattr(tw, "MOVINGAI_DIR", tmp_path)
    assert "MovingAI map not found" in (tw.movingai_skipped() or "")
    assert {f.map for f in tw.fleets((50,), 1)} == {tw.WAREHOUSE}


def test_fleets_are_seeded_on_distinct_free_cells() -> None:
    fleet = TaskFleet(tw.WAREHOUSE, 60, 5)
    starts, goals = fleet.tasks()
    assert (starts, goals) == fleet.tasks()
    assert len(set(starts) | set(goals)) == 120
    grid = tw.fleet_map(tw.WAREHOUSE)
    assert not any(grid.blocked[c] for c in starts + goals)
    assert fleet.tasks() != TaskFleet(tw.WAREHOUSE, 60, 6).tasks()
    with pytest.raises(OptionError, match="need 1000002 free cells"):
        TaskFleet(tw.WAREHOUSE, 500_001, 1).tasks()
    with pytest.raises(OptionError, match="fleet map 'nowhere' is unknown"):
        tw.fleet_map("nowhere")


def test_quality_is_the_relative_cost_increase_and_failure_is_a_conflict_or_unserved_task() -> None:
    case = TaskFleet(tw.WAREHOUSE, 4, 0)
    exact = FleetOutcome(cost=100, makespan=30, conflicts=0, served=4)
    same = fleet_quality(exact, exact, case)
    assert same.error == 0 and not same.degraded and not same.failed
    longer = fleet_quality(exact, FleetOutcome(103, 30, 0, 4), case)
    assert longer.error == pytest.approx(0.03) and longer.degraded and not longer.failed
    assert fleet_quality(exact, FleetOutcome(100, 31, 0, 4), case).degraded
    assert fleet_quality(exact, FleetOutcome(97, 30, 0, 4), case).error == 0
    assert fleet_quality(exact, FleetOutcome(100, 30, 1, 4), case).failed
    assert fleet_quality(exact, FleetOutcome(100, 30, 0, 3), case).failed


def test_run_and_safety_under_an_approximate_config() -> None:
    fleet = TaskFleet(tw.WAREHOUSE, 30, 9)
    exact = tw.run_fleet(fleet)
    with ak.use(tw.RECOMMENDED) as run:
        approx = tw.run_fleet(fleet)
    assert run.stats[ESTIMATE].executed > 0  # the sites were in force
    assert run.stats[CANDIDATES].executed > 0
    assert exact.conflicts == approx.conflicts == 0 and approx.served == 30
    assert approx.cost >= exact.cost * 0.9
    verdict = TaskSafety([fleet, TaskFleet(tw.WAREHOUSE, 20, 10)])(tw.RECOMMENDED)
    assert verdict.accepted and verdict.evidence == {"fleets": 2, "conflicts": 0, "unserved": 0}
