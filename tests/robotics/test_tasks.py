"""plan_tasks: the whole pipeline — valid assignments, conflict-free plans, stages, bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

import approxkit as ak
import energy
from robotics import (
    GridMap,
    InvalidCellError,
    OptionError,
    TaskError,
    cost_matrix,
    find_conflicts,
    maps,
    plan_tasks,
)
from robotics.fleets import fleet
from robotics.fleets.assign import GAP, VERIFIED
from robotics.fleets.tasks import STAGES, TaskPlan

APPROXIMATE = ak.Config({GAP: "value:0.05"})


def tasks(grid: GridMap, n: int, seed: int) -> tuple[list, list]:
    free = np.argwhere(~grid.blocked)
    cells = [tuple(map(int, c)) for c in free[np.random.default_rng(seed).choice(
        len(free), 2 * n, replace=False)]]
    return cells[:n], cells[n:]


@settings(max_examples=25)
@given(st.integers(0, 10_000), st.integers(2, 14), st.sampled_from([None, APPROXIMATE]))
def test_every_robot_gets_its_own_task_and_the_plan_has_no_conflicts(
        seed: int, n: int, config: ak.Config | None) -> None:
    grid = maps.random_warehouse(24, 30, seed=seed % 7)
    starts, goals = tasks(grid, n, seed)
    result = plan_tasks(grid, starts, goals, config=config)
    assert sorted(result.assignment) == list(range(n))
    assert len(set(result.assignment.values())) == n  # a permutation of the tasks
    for i, name in enumerate(result.robots):
        path = result.plan.paths[name]
        assert path[0] == starts[i] and path[-1] == goals[result.assignment[i]]
    assert result.conflicts == [] and find_conflicts(result.plan.paths) == []
    exact = cost_matrix(grid, starts, goals)
    optimum = exact[linear_sum_assignment(exact)].sum()
    chosen = sum(exact[i, j] for i, j in result.assignment.items())
    assert result.plan.cost_before == chosen >= optimum  # independent paths are optimal
    if config is None:
        assert chosen == optimum
    else:
        assert chosen <= 1.05 * optimum
    assert result.cost >= result.plan.cost_before and result.makespan == max(
        len(p) - 1 for p in result.plan.paths.values())


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 40), st.booleans())
def test_planning_takes_the_verified_assignments_paths_and_plans_the_same(
        seed: int, n: int, diagonal: bool) -> None:
    """Under `VERIFIED` the assignment searched every robot's path already: planning searches
    none again, and the plan (paths before and after repair, expansions, conflicts, repairs)
    is the one planned without taking them."""
    grid = maps.random_warehouse(24, 30, seed=seed % 7)
    starts, goals = tasks(grid, n, seed)

    def planned(reusable: object) -> tuple[TaskPlan, int]:
        with mock.patch.object(fleet, "astar_batch", wraps=fleet.astar_batch) as batch, \
                mock.patch.object(fleet, "astar", wraps=fleet.astar) as one, \
                mock.patch.object(fleet, "_reusable", reusable):
            result = plan_tasks(grid, starts, goals, config=VERIFIED, diagonal=diagonal)
        return result, sum(len(c.args[1]) for c in batch.call_args_list) + one.call_count

    taken, searched = planned(fleet._reusable)
    again, searched_again = planned(lambda ends, known: np.zeros(0, dtype=np.int64))
    assert taken.assignment.paths is not None and taken.assignment.paths.found.all()
    assert (searched, searched_again) == (0, n)
    assert dict(taken.plan.paths_before) == dict(again.plan.paths_before)
    assert dict(taken.plan.paths) == dict(again.plan.paths)
    assert taken.plan.expansions == again.plan.expansions
    assert taken.plan.conflicts_before == again.plan.conflicts_before
    assert taken.plan.repaired == again.plan.repaired and taken.conflicts == again.conflicts == []


def test_stages_are_named_timed_and_metered() -> None:
    grid = maps.random_warehouse(30, 30, seed=1)
    starts, goals = tasks(grid, 8, 3)
    result = plan_tasks(grid, starts, goals, meter=energy.ModelMeter(watts_per_thread=5.0))
    assert tuple(s.name for s in result.stages) == STAGES
    assert all(s.seconds >= 0 and s.joules is not None and s.joules >= 0 for s in result.stages)
    assert all(s.estimated and "5.0 W per hardware thread" in s.source for s in result.stages)
    assert result.seconds == pytest.approx(sum(s.seconds for s in result.stages))
    assert result.joules == pytest.approx(sum(s.joules or 0 for s in result.stages))
    assert result.stage("repair").name == "repair"
    with pytest.raises(KeyError, match="no stage 'plan'"):
        result.stage("plan")


def test_a_stage_entered_again_adds_to_the_stage_of_that_name() -> None:
    from contextlib import contextmanager

    from robotics.fleets.stages import StageMeter

    class Fixed(energy.ModelMeter):
        """Every window: 1 s, 0.5 CPU s and 2 J (so sums are known)."""

        @contextmanager
        def measure(self):  # type: ignore[override]
            yield energy.Sample(joules=2.0, seconds=1.0, cpu_seconds=0.5,
                                source="estimated: fixed")

    meter = StageMeter(Fixed())
    for name in ("cost matrix", "assignment solve", "cost matrix", "cost matrix"):
        with meter.stage(name):
            pass
    first, second = meter.stages
    assert (first.name, second.name) == ("cost matrix", "assignment solve")
    assert (first.seconds, first.cpu_seconds, first.joules) == (3.0, 1.5, 6.0)
    assert (second.seconds, second.cpu_seconds, second.joules) == (1.0, 0.5, 2.0)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 30))
def test_the_dense_method_reaches_the_same_optimum_through_the_same_stages(seed, n) -> None:
    grid = maps.random_warehouse(30, 36, seed=seed % 7)
    starts, goals = tasks(grid, n, seed)
    lazy = plan_tasks(grid, starts, goals)
    dense = plan_tasks(grid, starts, goals, method="dense")
    assert lazy.assignment.cost == dense.assignment.cost == lazy.plan.cost_before
    assert tuple(s.name for s in dense.stages) == STAGES and dense.conflicts == []
    assert isinstance(dense.assignment.costs, np.ndarray)  # the dense matrix
    with pytest.raises(OptionError, match="assignment method 'greedy' is not allowed"):
        plan_tasks(grid, starts, goals, method="greedy")


def test_without_repair_the_conflicts_are_reported_not_removed() -> None:
    grid = GridMap.from_ascii("""
        #.#
        ...
        #.#
    """)  # whichever task each robot gets, both cross the centre at t = 1
    result = plan_tasks(grid, [(1, 0), (0, 1)], [(1, 2), (2, 1)], repair=False)
    assert result.conflicts and result.conflicts == result.plan.conflicts_before
    repaired = plan_tasks(grid, [(1, 0), (0, 1)], [(1, 2), (2, 1)])
    assert repaired.conflicts == [] and repaired.plan.repaired and repaired.cost == 5


ROOM = GridMap.from_ascii("""
    ....#..
    ....#..
    ....#..
""")


@pytest.mark.parametrize(("starts", "goals", "error", "message"), [
    ([(0, 0)], [(0, 4)], InvalidCellError, r"task 0 \(0, 4\) is blocked"),
    ([(0, 0), (1, 1)], [(2, 2)], TaskError,
     r"2 robots but 1 tasks: robot 1 at \(1, 1\)"),
    ([(0, 0), (0, 0)], [(2, 2), (2, 3)], TaskError, r"robots 0 and 1 are both at \(0, 0\)"),
    ([(0, 0), (1, 0)], [(2, 2), (2, 2)], TaskError, r"tasks 0 and 1 are both at \(2, 2\)"),
    ([(0, 0), (0, 6)], [(2, 2), (2, 3)], TaskError,
     r"robot 1 at \(0, 6\) can reach no task left \(task \d at \(2, \d\)"),
    ([], [(2, 2)], TaskError, "no robots"),
])
def test_bad_input_is_a_typed_error_naming_robot_task_and_cell(
        starts: list, goals: list, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        plan_tasks(ROOM, starts, goals)


def test_the_cli_reports_bad_tasks_in_one_line_with_exit_2(tmp_path: Path) -> None:
    target = tmp_path / "bad_tasks.py"
    target.write_text(
        "import approxkit as ak\n"
        "from robotics import GridMap, plan_tasks\n"
        "grid = GridMap.from_ascii('....#..')\n"
        "workload = ak.Workload('bad', lambda case: plan_tasks(grid, [(0, 0), (0, 6)], "
        "[(0, 1), (0, 2)]), [0], lambda e, a, c: 0.0,\n"
        "                       sites=['robotics.fleets.assign.assign_tasks:gap'])\n")
    done = subprocess.run([sys.executable, "-m", "approxkit", "profile", "bad_tasks:workload",
                           "--db", str(tmp_path / "s.sqlite"), "--no-progress"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "robot 1 at (0, 6) can reach no task left" in lines[0]
