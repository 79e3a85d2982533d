"""Fleets at scale: repair of a crowded warehouse, incremental reservations, the goal wait."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import approxkit as ak
from robotics import FleetError, NoPathError, Robot, find_conflicts, maps, plan_fleet
from robotics.fleets.spacetime import Reservations, spacetime_astar
from robotics.planning.grid import GridMap
from tests.robotics.test_fleet import check_mission

WEIGHT = "robotics.astar.astar:weight"


def random_fleet(grid: GridMap, n: int, seed: int) -> list[Robot]:
    """``n`` robots with distinct random free starts and distinct random free goals."""
    free = np.argwhere(~grid.blocked)
    rng = np.random.default_rng(seed)
    starts = free[rng.choice(len(free), n, replace=False)].tolist()
    goals = free[rng.choice(len(free), n, replace=False)].tolist()
    return [Robot(f"r{i:03d}", tuple(s), [tuple(g)]) for i, (s, g) in enumerate(zip(starts, goals,
                                                                                    strict=True))]


@pytest.mark.parametrize("config", [None, ak.Config({WEIGHT: "value:1.5"})],
                         ids=["exact", "weight-1.5"])
def test_crowded_warehouse_is_repaired_touching_only_conflicting_robots(config):
    grid = maps.random_warehouse(80, 80, seed=3)
    robots = random_fleet(grid, 60, seed=4)
    plan = plan_fleet(grid, robots, config=config, repair=True)
    assert plan.conflicts_before == find_conflicts(plan.paths_before)
    assert len(plan.conflicts_before) > 10  # crowded enough to need real repair
    assert find_conflicts(plan.paths) == []
    for robot in robots:
        check_mission(grid, robot, plan.paths[robot.name])
    changed = {n for n in plan.paths if plan.paths[n] != plan.paths_before[n]}
    assert changed <= set(plan.repaired)
    in_conflict = {n for c in plan.conflicts_before for n in c.robots}
    if plan.strategy == "prioritised-all":  # the documented last resort replans everyone
        assert set(plan.repaired) == {r.name for r in robots}
    else:
        assert plan.strategy in ("targeted", "prioritised-conflicting")
        assert set(plan.repaired) <= in_conflict
        assert len(set(plan.repaired)) == len(plan.repaired)  # each robot at most once


def test_targeted_repair_matches_the_rerun_everything_reference():
    """The incremental loop (reservations updated in place, conflicts dropped by robot) makes
    the same choices as re-running find_conflicts and rebuilding reservations every time."""
    grid = maps.random_warehouse(40, 40, seed=1)
    robots = random_fleet(grid, 30, seed=2)
    plan = plan_fleet(grid, robots, repair=True)
    assert plan.strategy == "targeted"
    by_name = {r.name: r for r in robots}
    paths, repaired = dict(plan.paths_before), []
    conflicts = find_conflicts(paths)
    while conflicts:
        count = Counter(n for c in conflicts for n in c.robots)
        for name in sorted(count, key=lambda n: (-count[n], n)):
            others = Reservations({n: p for n, p in paths.items() if n != name})
            robot = by_name[name]
            try:
                paths[name] = spacetime_astar(grid, robot.start, robot.waypoints,
                                              reservations=others).cells
            except NoPathError:
                continue
            repaired.append(name)
            break
        conflicts = find_conflicts(paths)
    assert plan.repaired == tuple(repaired)
    assert plan.paths == paths


cells = st.tuples(st.integers(0, 5), st.integers(0, 5))
walk = st.lists(cells, min_size=1, max_size=8)


def chebyshev(a, b):
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


@settings(max_examples=60)
@given(st.dictionaries(st.sampled_from("abcde"), walk, min_size=1), st.lists(cells, max_size=2),
       st.integers(0, 1), st.sampled_from(["stay", "vanish"]), st.data())
def test_reservations_answer_like_their_definition_after_adds_and_removes(
        paths, blocked, clearance, at_goal, data):
    kinds = ("vertex", "swap", "following")
    # build them the long way: everything, plus decoys that are removed again
    res = Reservations(at_goal=at_goal, clearance=clearance, kinds=kinds)
    decoys = data.draw(st.dictionaries(st.sampled_from("vwxyz"), walk, max_size=3))
    for name, path in {**decoys, **paths}.items():
        res.add(name, path)
    for cell in blocked + [(9, 9)]:
        res.block(cell)
    res.unblock((9, 9))
    for name in decoys:
        res.remove(name)
    horizon = max(len(p) for p in paths.values()) + 2

    def at(p, t):  # where a robot is at t, or None when it is gone
        return p[min(t, len(p) - 1)] if at_goal == "stay" or t < len(p) else None

    assert res.static_from == horizon - 2
    for t in range(horizon):
        for cell in [(r, c) for r in range(-1, 7) for c in range(-1, 7)]:
            near = any(at(p, t) is not None and chebyshev(at(p, t), cell) <= clearance
                       for p in paths.values()) or any(chebyshev(b, cell) <= clearance
                                                       for b in blocked)
            assert res.occupied(t, cell) == near, (t, cell)
            entering = any(t + 1 < len(p) and p[t + 1] == cell and p[t] != cell
                           for p in paths.values())
            assert res.may_be_at(t, cell) == (not near and not entering)
            later = any(chebyshev(at(p, s), cell) <= clearance for p in paths.values()
                        for s in range(t, horizon) if at(p, s) is not None)
            held = any(chebyshev(b, cell) <= clearance for b in blocked)
            assert res.can_stay(t, cell) == (not later and not held)
            v = (cell[0], cell[1] + 1)
            swapping = any(t + 1 < len(p) and p[t] == v and p[t + 1] == cell
                           for p in paths.values())
            following = any(at(p, t) == v for p in paths.values())
            if not swapping and not following:
                assert res.step_allowed(t, cell, v) == res.may_be_at(t + 1, v)
            else:
                assert not res.step_allowed(t, cell, v)


def test_waiting_for_the_goal_does_not_fill_the_space_time_cone():
    # another robot is on b's goal until t=149: b must arrive after it, and should not search
    # every (cell, t) it could reach before then (30 x 30 cells x 150 steps)
    grid = GridMap(np.zeros((30, 30), dtype=bool))
    passer = [(0, 29)] * 149 + [(0, 28), (0, 27), (1, 27)]
    res = Reservations({"a": passer})
    found = spacetime_astar(grid, (29, 0), [(0, 28)], reservations=res)
    assert len(found.cells) - 1 == 150  # the earliest arrival: right after a has left (t=149)
    assert find_conflicts({"a": passer, "b": found.cells}) == []
    assert found.expansions < 2_000


def test_reservations_changes_name_the_bad_robot():
    res = Reservations({"a": [(0, 0), (0, 1)]})
    with pytest.raises(FleetError, match="robot 'a' already has a reserved path"):
        res.add("a", [(1, 1)])
    with pytest.raises(FleetError, match="robot 'zz' has no reserved path"):
        res.remove("zz")
    with pytest.raises(FleetError, match="path of robot 'b' is not a non-empty sequence"):
        res.add("b", [])
    with pytest.raises(FleetError, match="path of robot 'c' cannot be reserved"):
        res.add("c", [(0, 1 << 21)])
    assert res.remove("a").tolist() == [[0, 0], [0, 1]]
    assert not res.occupied(1, (0, 1)) and res.static_from == 0
