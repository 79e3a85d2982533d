"""plan_fleet: valid timed paths, missions with dwell, and repair that is conflict-free."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import approxkit as ak
from robotics import (
    FleetError,
    GridMap,
    InvalidCellError,
    NoPathError,
    RepairError,
    Robot,
    Scenario,
    astar,
    find_conflicts,
    maps,
    plan_fleet,
)
from robotics.fleets.repair import repair_paths
from robotics.testing import fleets
from tests.robotics.test_conflicts import brute_force

NEIGHBOURS = "robotics.astar.astar:neighbours"
OPEN_SCAN = "robotics.astar.astar:open_scan"


def check_mission(grid, robot, cells, diagonal=False):
    """The path starts on the start, makes single moves or waits on free cells, visits the
    waypoints in order waiting ``dwell`` steps at each intermediate one, and ends on the goal."""
    assert cells[0] == robot.start
    for (r0, c0), (r1, c1) in zip(cells, cells[1:], strict=False):
        dr, dc = abs(r0 - r1), abs(c0 - c1)
        assert (max(dr, dc) <= 1) if diagonal else (dr + dc <= 1), (r0, c0, r1, c1)
        assert not grid.blocked[r1, c1]
        if dr and dc:
            assert not grid.blocked[r0, c1] and not grid.blocked[r1, c0]
    t = 0
    for k, w in enumerate(robot.waypoints):
        t = cells.index(w, t)
        if k < len(robot.waypoints) - 1:
            assert cells[t:t + robot.dwell + 1] == [w] * (robot.dwell + 1)
            t += robot.dwell
    assert cells[-1] == robot.goal


def room_robots(dwell=3):
    return [Robot(n, r[0], r[1:], dwell=dwell) for n, r in maps.PAPER_ROOM_ROUTES.items()]


def warehouse_robots():
    return [Robot(n, r[0], r[1:]) for n, r in maps.PAPER_WAREHOUSE_ROUTES.items()]


@settings(max_examples=60)
@given(fleets(), st.booleans())
def test_independent_paths_are_joined_exact_legs(scenario, diagonal):
    plan = plan_fleet(scenario.grid, scenario.robots, diagonal=diagonal)
    for robot in scenario.robots:
        cells = plan.paths[robot.name]
        check_mission(scenario.grid, robot, cells, diagonal)
        legs, here = 0, robot.start
        for w in robot.waypoints:
            legs += len(astar(scenario.grid, here, w, diagonal=diagonal).cells) - 1
            here = w
        assert plan.costs[robot.name] == legs + robot.dwell * (len(robot.waypoints) - 1)
    assert plan.cost == sum(plan.costs.values())
    assert plan.paths == plan.paths_before and plan.conflicts_before is None


def test_room_mission_meets_at_the_table_and_dwells():
    grid = maps.room()
    plan = plan_fleet(grid, room_robots(dwell=3))
    for robot in room_robots(dwell=3):
        check_mission(grid, robot, plan.paths[robot.name])
        meet = plan.paths[robot.name].index(robot.waypoints[0])
        assert plan.paths[robot.name][meet:meet + 4] == [robot.waypoints[0]] * 4


def repaired_is_safe(scenario, plan, kinds, clearance, at_goal, diagonal=False):
    assert find_conflicts(plan.paths, kinds=kinds, clearance=clearance, at_goal=at_goal) == []
    # and by the definitions read literally: every pair, every step, every kind asked for
    assert brute_force(plan.paths, kinds, clearance, at_goal) == set()
    for robot in scenario.robots:
        check_mission(scenario.grid, robot, plan.paths[robot.name], diagonal)
    changed = {n for n in plan.paths if plan.paths[n] != plan.paths_before[n]}
    assert changed <= set(plan.repaired)
    if plan.strategy in ("independent", "targeted", "prioritised-conflicting"):
        conflicting = {n for c in plan.conflicts_before for n in c.robots}
        assert set(plan.repaired) <= conflicting  # only conflicting robots are touched
    assert (plan.strategy == "independent") == (plan.conflicts_before == [])


#: examples of each repair property: 1,000 (with both, 2,000 generated scenarios repaired), but
#: the profile's own count under `mutate`, where tools/mutate.py runs them for every mutant of
#: repair.py (the same examples each time; the per-mutant cost is what makes that suite slow)
REPAIRED = settings.default.max_examples if settings.get_current_profile_name() == "mutate" else 1000


@settings(max_examples=REPAIRED)
@given(
    fleets(well_formed=True, max_robots=4),
    st.sampled_from([("vertex", "swap"), ("vertex", "swap", "edge", "following")]),
    st.sampled_from(["stay", "vanish"]),
    st.booleans(),
)
def test_repair_is_conflict_free_on_well_formed_fleets(scenario, kinds, at_goal, diagonal):
    plan = plan_fleet(scenario.grid, scenario.robots, repair=True, kinds=kinds,
                      at_goal=at_goal, diagonal=diagonal)
    repaired_is_safe(scenario, plan, kinds, 0, at_goal, diagonal)


@settings(max_examples=REPAIRED)
@given(fleets(max_robots=5), st.integers(0, 1), st.sampled_from(["stay", "vanish"]))
def test_repair_is_conflict_free_or_says_why(scenario, clearance, at_goal):
    try:
        plan = plan_fleet(scenario.grid, scenario.robots, repair=True, clearance=clearance,
                          at_goal=at_goal)
    except RepairError as exc:  # 15 of 100 examples: robots that start or park too close
        named = [r.name for r in scenario.robots if repr(r.name) in str(exc)]
        assert named and ("no plan can avoid" in str(exc) or "failed in every order" in str(exc))
        return
    repaired_is_safe(scenario, plan, ("vertex", "swap"), clearance, at_goal)


@settings(max_examples=40)
@given(fleets(well_formed=True), st.sampled_from([0.5, 0.75, 0.88]),
       st.sampled_from(["tuned", "textbook"]))
def test_repair_under_an_approximate_config(scenario, rate, variant):
    site = NEIGHBOURS if variant == "tuned" else OPEN_SCAN
    cfg = ak.Config({site: f"modulo:{rate}"})
    plan = plan_fleet(scenario.grid, scenario.robots, config=cfg, repair=True, variant=variant)
    repaired_is_safe(scenario, plan, ("vertex", "swap"), 0, "stay")
    for name in plan.lost:  # planned exactly after the approximate planner lost a leg
        assert plan.paths_before[name] == plan_fleet(
            scenario.grid, [r for r in scenario.robots if r.name == name], variant=variant
        ).paths[name]


def test_repair_replans_only_one_of_two_conflicting_robots():
    # both cross the same cell at the same time; one detour or wait is enough
    grid = maps.room()
    robots = [Robot("a", (5, 0), [(5, 8)]), Robot("b", (1, 4), [(9, 4)])]
    plan = plan_fleet(grid, robots, repair=True)
    assert [c.kind for c in plan.conflicts_before] == ["vertex"]
    assert plan.strategy == "targeted" and len(plan.repaired) == 1
    kept = ({"a", "b"} - set(plan.repaired)).pop()
    assert plan.paths[kept] == plan.paths_before[kept]
    assert find_conflicts(plan.paths) == []
    assert plan.cost > plan.cost_before  # the repaired robot waits or detours


def test_paper_warehouse_case_is_repaired_under_perforation():
    grid = maps.warehouse()
    cfg = ak.Config({OPEN_SCAN: "modulo:0.6"})
    unsafe = plan_fleet(grid, warehouse_robots(), config=cfg, variant="textbook")
    found = find_conflicts(unsafe.paths)
    assert found  # the paper's point: each path is fine, the fleet collides
    safe = plan_fleet(grid, warehouse_robots(), config=cfg, variant="textbook", repair=True)
    assert safe.conflicts_before == found
    assert find_conflicts(safe.paths) == [] and len(safe.repaired) == 1
    # what docs/robotics.md ("Goals held forever") shows of this case
    assert [str(c) for c in found] == [
        "vertex conflict between 'robot1' and 'robot2' at t=24, cells (19, 14), (19, 14)"]
    assert (safe.repaired, safe.strategy, safe.cost) == (("robot1",), "targeted", 55)


def test_repair_rejects_unrepairable_fleets():
    grid = maps.room()
    same_start = [Robot("a", (0, 0), [(5, 5)]), Robot("b", (0, 0), [(6, 6)])]
    with pytest.raises(RepairError, match="'a' and 'b' start"):
        plan_fleet(grid, same_start, repair=True)
    same_goal = [Robot("a", (0, 0), [(5, 5)]), Robot("b", (0, 3), [(5, 5)])]
    with pytest.raises(RepairError, match="stay on their goals"):
        plan_fleet(grid, same_goal, repair=True)
    plan = plan_fleet(grid, same_goal, repair=True, at_goal="vanish")
    assert find_conflicts(plan.paths, at_goal="vanish") == []


def test_repair_error_when_robots_must_pass_in_a_one_wide_corridor():
    corridor = GridMap.from_ascii("....")
    robots = [Robot("a", (0, 0), [(0, 3)]), Robot("b", (0, 3), [(0, 0)])]
    with pytest.raises(RepairError, match="^no conflict-free plan for robots 'a', 'b': prioritised "
                                          "planning failed in every order tried$"):
        plan_fleet(corridor, robots, repair=True)


@given(st.text(min_size=1), st.tuples(st.integers(0, 99), st.integers(0, 99)),
       st.tuples(st.integers(0, 99), st.integers(0, 99)))
def test_a_robot_made_unchecked_is_the_robot_made_checked(name, start, goal):
    """`Robot._unchecked` (for cells checked already) makes the robot ``Robot`` makes: equal,
    the same hash, fields and repr."""
    checked, unchecked = Robot(name, start, (goal,)), Robot._unchecked(name, start, goal)
    assert unchecked == checked and hash(unchecked) == hash(checked)
    assert repr(unchecked) == repr(checked) and unchecked.goal == goal
    assert (unchecked.name, unchecked.start, unchecked.waypoints, unchecked.dwell) == (
        checked.name, checked.start, checked.waypoints, checked.dwell)


def test_bad_robots():
    grid = maps.room()
    with pytest.raises(FleetError, match="no waypoints"):
        Robot("a", (0, 0), [])
    with pytest.raises(FleetError, match="robot 'a': 3 is not a .row, col. cell"):
        Robot("a", (0, 0), (3, 4))
    with pytest.raises(FleetError, match="robot 'a': 7 is not"):
        Robot("a", 7, [(3, 4)])
    with pytest.raises(FleetError, match=r"\(0, 0.5\) is not a .row, col. cell of integers"):
        Robot("a", (0, 0.5), [(3, 4)])
    robot = Robot("a", [0, 0], np.array([[3, 4]]))
    assert robot.start == (0, 0) and robot.waypoints == ((3, 4),)
    assert type(robot.waypoints[0][0]) is int
    with pytest.raises(FleetError, match="dwell -1"):
        Robot("a", (0, 0), [(3, 4)], dwell=-1)
    with pytest.raises(FleetError, match="named 'a'"):
        Scenario(grid, [Robot("a", (0, 0), [(1, 1)]), Robot("a", (2, 2), [(1, 2)])])
    with pytest.raises(InvalidCellError, match="waypoint 0 of robot 'a'"):
        plan_fleet(grid, [Robot("a", (0, 0), [(10, 13)])])  # the table
    walled = GridMap.from_ascii("..#..")
    with pytest.raises(NoPathError, match="robot 'a'"):
        plan_fleet(walled, [Robot("a", (0, 0), [(0, 4)])])


def test_scenario_plan_is_plan_fleet():
    scenario = Scenario(maps.room(), room_robots(), name="room")
    assert scenario.plan(repair=True).paths == plan_fleet(
        scenario.grid, scenario.robots, repair=True
    ).paths


def test_prioritised_fallback_when_targeted_repair_is_stuck():
    # found by the property test: no single conflicting robot can be replanned around the
    # others' paths, so the fleet is re-planned robot by robot (revised prioritised planning)
    grid = GridMap.from_ascii("...\n...\n##.\n...")
    robots = [
        Robot("r0", (3, 1), [(0, 1)], dwell=2),
        Robot("r1", (0, 0), [(0, 2)], dwell=2),
        Robot("r2", (1, 0), [(1, 1)]),
        Robot("r3", (3, 0), [(1, 2)], dwell=1),
    ]
    plan = plan_fleet(grid, robots, repair=True)
    assert [(c.kind, c.robots) for c in plan.conflicts_before] == [("vertex", ("r0", "r1"))]
    assert plan.strategy == "prioritised-all"
    assert plan.repaired == ("r0", "r1", "r2", "r3")
    assert find_conflicts(plan.paths) == []
    for robot in robots:
        check_mission(grid, robot, plan.paths[robot.name])


@settings(max_examples=40)
@given(fleets(well_formed=True, max_robots=4),
       st.sampled_from([("vertex", "swap"), ("vertex", "swap", "edge", "following")]))
def test_repair_given_the_conflicts_equals_repair_finding_them(scenario, kinds):
    """The conflicts a caller has found already (plan_tasks does) are used as they are."""
    before = plan_fleet(scenario.grid, scenario.robots).paths
    found = find_conflicts(before, kinds=kinds)
    options = {"kinds": kinds, "clearance": 0, "at_goal": "stay", "diagonal": False}
    given_ = repair_paths(scenario.grid, scenario.robots, before, conflicts=found, **options)
    searched = repair_paths(scenario.grid, scenario.robots, before, **options)
    assert given_ == searched
    assert given_.conflicts_before == found
    assert brute_force(given_.paths, kinds, 0, "stay") == set()
    # conflicts given are trusted: none given, nothing repaired
    untouched = repair_paths(scenario.grid, scenario.robots, before, conflicts=[], **options)
    assert untouched.paths == before and untouched.strategy == "independent"


@settings(max_examples=40)
@given(fleets(well_formed=True, max_robots=4))
def test_repair_hands_on_its_paths_flat_when_given_them_flat(scenario):
    """With the plan before as a `TimedPaths`, a targeted repair's `timed` is its paths, flat
    (the pipeline verifies those); otherwise, or after a fallback, there is none."""
    from robotics.fleets.paths import TimedPaths

    before = plan_fleet(scenario.grid, scenario.robots).paths
    options = {"kinds": ("vertex", "swap"), "clearance": 0, "at_goal": "stay",
               "diagonal": False}
    flat = repair_paths(scenario.grid, scenario.robots, before, timed=TimedPaths.of(before),
                        **options)
    assert flat == repair_paths(scenario.grid, scenario.robots, before, **options)
    if flat.strategy == "targeted":
        assert flat.timed is not None
        assert {n: p.tolist() for n, p in flat.timed.items()} == \
            {n: [list(c) for c in p] for n, p in flat.paths.items()}
    else:
        assert flat.timed is None


def test_repair_counts_the_expansions_of_the_replanning_it_did():
    from robotics.fleets.spacetime import Reservations, spacetime_astar

    grid = maps.room()
    robots = [Robot("a", (5, 0), [(5, 8)]), Robot("b", (1, 4), [(9, 4)])]
    plan = plan_fleet(grid, robots, repair=True)
    (name,) = plan.repaired
    robot = next(r for r in robots if r.name == name)
    others = {n: p for n, p in plan.paths_before.items() if n != name}
    alone = spacetime_astar(grid, robot.start, robot.waypoints, dwell=robot.dwell,
                            reservations=Reservations(others, at_goal="stay", clearance=0,
                                                      kinds=("vertex", "swap")))
    assert alone.cells == plan.paths[name]
    assert plan.repair_expansions == alone.expansions > 0


def test_unrepairable_starts_and_goals_are_named_within_the_clearance():
    grid = maps.room()
    near_starts = [Robot("a", (0, 0), [(5, 5)]), Robot("b", (1, 1), [(6, 8)])]
    with pytest.raises(RepairError, match=r"^robots 'a' and 'b' start within clearance 1 "
                                          r"\(\(0, 0\), \(1, 1\)\); no plan can avoid that conflict$"):
        plan_fleet(grid, near_starts, repair=True, clearance=1)
    near_goals = [Robot("a", (0, 0), [(5, 5)]), Robot("b", (0, 6), [(6, 6)])]
    with pytest.raises(RepairError, match=r"^robots 'a' and 'b' stay on their goals within "
                                          r"clearance 1 \(\(5, 5\), \(6, 6\)\); no plan"):
        plan_fleet(grid, near_goals, repair=True, clearance=1)


def test_with_vanish_robots_may_share_a_goal_and_still_be_repaired():
    # a and b end on one cell (each vanishes on arrival); c and d cross: a conflict to repair
    grid = maps.room()
    robots = [Robot("a", (0, 0), [(3, 3)]), Robot("b", (0, 6), [(3, 3)]),
              Robot("c", (5, 0), [(5, 8)]), Robot("d", (1, 4), [(9, 4)])]
    plan = plan_fleet(grid, robots, repair=True, at_goal="vanish")
    assert plan.conflicts_before and plan.strategy != "independent"
    assert find_conflicts(plan.paths, at_goal="vanish") == []
    with pytest.raises(RepairError, match="stay on their goals"):
        plan_fleet(grid, robots, repair=True)


def test_repair_replans_with_the_moves_asked_for_and_counts_every_replanning(monkeypatch):
    import robotics.fleets.repair as repair_module

    real, found = repair_module.spacetime_astar, []

    def counted(*args, **kwargs):
        path = real(*args, **kwargs)
        found.append((kwargs["diagonal"], path.expansions))
        return path

    monkeypatch.setattr(repair_module, "spacetime_astar", counted)
    grid = GridMap.from_ascii("...\n...\n##.\n...")  # prioritised-all: four robots replanned
    robots = [Robot("r0", (3, 1), [(0, 1)], dwell=2), Robot("r1", (0, 0), [(0, 2)], dwell=2),
              Robot("r2", (1, 0), [(1, 1)]), Robot("r3", (3, 0), [(1, 2)], dwell=1)]
    plan = plan_fleet(grid, robots, repair=True)
    assert plan.strategy == "prioritised-all" and len(found) >= 4
    assert plan.repair_expansions == sum(e for _, e in found)
    found.clear()
    crossing = [Robot("a", (5, 0), [(5, 8)]), Robot("b", (1, 4), [(9, 4)])]
    diagonal = plan_fleet(maps.room(), crossing, repair=True, diagonal=True)
    assert diagonal.repaired and found and all(d is True for d, _ in found)
    assert find_conflicts(diagonal.paths) == []
