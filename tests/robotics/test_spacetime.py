"""Space-time A*: valid timed paths, optimal arrival, and no conflict with the reservations."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotics import GridMap, NoPathError, astar, find_conflicts
from robotics.fleets.spacetime import Reservations, spacetime_astar
from robotics.testing import fleets

CORRIDOR = GridMap.from_ascii(
    """
    .....
    ##.##
    """
)


def exact_paths(grid, robots):
    """Each robot's exact independent path through its waypoints (tuned A* leg by leg)."""
    paths = {}
    for r in robots:
        cells, here = [r.start], r.start
        for w in r.waypoints:
            cells += astar(grid, here, w).cells[1:]
            here = w
        paths[r.name] = cells
    return paths


def is_timed_path(grid, cells, start):
    """Starts at start; each step is a wait or one 4-connected move onto a free cell."""
    if cells[0] != start:
        return False
    for (r0, c0), (r1, c1) in zip(cells, cells[1:], strict=False):
        if abs(r0 - r1) + abs(c0 - c1) > 1 or grid.blocked[r1, c1]:
            return False
    return True


def visits(cells, waypoints, dwell):
    """The earliest visiting schedule: each waypoint in order, then ``dwell`` repeats of it."""
    t = 0
    for k, w in enumerate(waypoints):
        while t < len(cells) and cells[t] != w:
            t += 1
        if t == len(cells):
            return False
        if k < len(waypoints) - 1:
            if cells[t:t + dwell + 1] != [w] * (dwell + 1):
                return False
            t += dwell
    return cells[-1] == waypoints[-1]


@settings(max_examples=60)
@given(fleets(max_robots=1, min_robots=1))
def test_without_reservations_arrival_is_the_sum_of_exact_legs(scenario):
    (robot,) = scenario.robots
    found = spacetime_astar(scenario.grid, robot.start, robot.waypoints, dwell=robot.dwell)
    here, steps = robot.start, 0
    for w in robot.waypoints:
        steps += len(astar(scenario.grid, here, w).cells) - 1
        here = w
    steps += robot.dwell * (len(robot.waypoints) - 1)
    assert len(found.cells) - 1 == steps
    assert is_timed_path(scenario.grid, found.cells, robot.start)
    assert visits(found.cells, list(robot.waypoints), robot.dwell)


@settings(max_examples=80)
@given(
    fleets(min_robots=2, max_robots=4),
    st.sampled_from([("vertex", "swap"), ("vertex", "swap", "following")]),
    st.integers(0, 1),
    st.sampled_from(["stay", "vanish"]),
)
def test_path_avoids_every_reserved_conflict(scenario, kinds, clearance, at_goal):
    *others, robot = scenario.robots
    paths = exact_paths(scenario.grid, others)  # the others follow their exact independent paths
    res = Reservations(paths, at_goal=at_goal, clearance=clearance, kinds=kinds)
    try:
        found = spacetime_astar(scenario.grid, robot.start, robot.waypoints, dwell=robot.dwell,
                                reservations=res)
    except NoPathError:
        return  # possible: another robot may block a corridor for good
    assert is_timed_path(scenario.grid, found.cells, robot.start)
    assert visits(found.cells, list(robot.waypoints), robot.dwell)
    mine = find_conflicts({**paths, robot.name: found.cells}, kinds=kinds + ("edge",),
                          clearance=clearance, at_goal=at_goal)
    assert [c for c in mine if robot.name in c.robots] == []


def test_waits_for_a_robot_to_pass_a_corridor():
    # a walks along the top row; b must come up the only gap without meeting it
    a = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4)]
    found = spacetime_astar(CORRIDOR, (1, 2), [(0, 0)], reservations=Reservations({"a": a}))
    assert find_conflicts({"a": a, "b": found.cells}, kinds=("vertex", "swap", "edge")) == []
    # exact would take 3 steps; b waits for a to pass, yet cannot overtake it
    assert len(found.cells) - 1 > 3


def test_does_not_finish_where_another_robot_passes_later():
    # b's goal (0, 2) is crossed by a at t=4: b may not arrive earlier and stay there
    a = [(0, 4), (0, 4), (0, 3), (0, 3), (0, 2), (0, 1), (0, 0)]
    found = spacetime_astar(CORRIDOR, (1, 2), [(0, 2)], reservations=Reservations({"a": a}))
    b = found.cells
    assert b[-1] == (0, 2)
    assert len(b) - 1 > 4  # it arrives only after a has passed
    assert find_conflicts({"a": a, "b": b}) == []


def test_goal_held_forever_blocks_the_corridor():
    # a parks on the gap for good: b cannot get through
    a = [(0, 1), (0, 2)]
    with pytest.raises(NoPathError, match="no conflict-free path"):
        spacetime_astar(CORRIDOR, (1, 2), [(0, 4)], reservations=Reservations({"a": a}))
    # if a vanishes on arrival, b waits a step and goes
    res = Reservations({"a": a}, at_goal="vanish")
    found = spacetime_astar(CORRIDOR, (1, 2), [(0, 4)], reservations=res)
    assert find_conflicts({"a": a, "b": found.cells}, at_goal="vanish") == []


def test_a_grids_array_of_held_cells_is_reused_only_once_its_reservations_are_gone():
    """Reservations of one grid and thread take over the padded array of held cells of the
    last one when that is gone (cleared first), never while it is still in use."""
    grid = GridMap(CORRIDOR.blocked.copy())
    parked = Reservations({"a": [(0, 1), (0, 2)]})  # holds the gap (0, 2) for good
    with pytest.raises(NoPathError):
        spacetime_astar(grid, (1, 2), [(0, 4)], reservations=parked)
    held = parked.compiled(grid)[2]
    free = Reservations()  # while `parked` lives: an array of its own
    assert free.compiled(grid)[2] is not held
    assert spacetime_astar(grid, (1, 2), [(0, 4)], reservations=free).cells[-1] == (0, 4)
    with pytest.raises(NoPathError):  # `parked` still holds the gap
        spacetime_astar(grid, (1, 2), [(0, 4)], reservations=parked)
    del free
    parked_too = Reservations({"a": [(0, 1), (0, 2)]})
    held = parked_too.compiled(grid)[2]
    del parked_too
    again = Reservations()  # takes over the array that held the gap, cleared
    assert again.compiled(grid)[2] is held
    assert spacetime_astar(grid, (1, 2), [(0, 4)], reservations=again).cells[-1] == (0, 4)


def test_a_held_cell_added_after_the_array_was_made_is_cleared_for_the_next_owner():
    """The grid's array of held cells passes to the next Reservations reset where its last
    owner set it, including holds `add` set after the array was made."""
    grid = GridMap(CORRIDOR.blocked.copy())
    parked = Reservations()
    held = parked.compiled(grid)[2]
    parked.add("a", [(0, 1), (0, 2)])  # holds the gap (0, 2) for good, set into `held`
    with pytest.raises(NoPathError):
        spacetime_astar(grid, (1, 2), [(0, 4)], reservations=parked)
    del parked
    again = Reservations()
    assert again.compiled(grid)[2] is held
    assert spacetime_astar(grid, (1, 2), [(0, 4)], reservations=again).cells[-1] == (0, 4)


def test_the_slots_of_one_cell_at_many_times_spread_over_the_table():
    """Keys differ in the time (the high bits) for a cell that robots pass again and again: the
    slots they start probing from must differ too, or every look-up walks one long run."""
    from robotics.fleets import spacetime_kernels as k

    mask = (1 << 16) - 1
    for tag in (k.VERTEX, k.MOVE0 + 5):
        slots = {int(k._slot(k.key(t, tag, 12, 34), mask)) for t in range(2000)}
        assert len(slots) > 1900  # about what 2,000 random slots of 65,536 give (~1,970)


def test_a_found_path_as_an_array_is_its_cells():
    found = spacetime_astar(CORRIDOR, (1, 2), [(0, 4), (0, 0)], dwell=1)
    assert found.array.dtype == np.int64 and found.array.tolist() == [list(c) for c in found.cells]


def test_max_time_bounds_the_arrival():
    a = [(0, 1), (0, 1), (0, 1), (0, 1), (0, 2), (0, 3)]
    res = Reservations({"a": a}, at_goal="vanish")
    with pytest.raises(NoPathError, match="by t=2"):
        spacetime_astar(CORRIDOR, (0, 0), [(0, 2)], reservations=res, max_time=2)


def test_deterministic():
    a = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4)]
    res = Reservations({"a": a}, at_goal="vanish")
    runs = [spacetime_astar(CORRIDOR, (1, 2), [(0, 4), (0, 0)], dwell=1, reservations=res)
            for _ in range(3)]
    assert runs[0] == runs[1] == runs[2]


def test_a_search_that_outgrows_its_room_goes_on_where_it_stopped(monkeypatch):
    from robotics import maps
    from robotics.fleets import spacetime
    from robotics.fleets import spacetime_kernels as k

    grid = maps.random_warehouse(30, 30, seed=2)
    free = grid.free_cells()
    others = {f"r{i}": astar(grid, free[i], free[-1 - i]).cells for i in range(6)}
    res = Reservations(others)
    roomy = spacetime_astar(grid, free[40], [free[-40]], reservations=res)
    calls = []

    def search(*args):
        found = original(*args)
        calls.append(found[:2])
        return found

    original = k.search
    monkeypatch.setattr(k, "search", search)
    monkeypatch.setattr(spacetime, "ROOM", 2)  # room for two nodes: it grows 2 -> 8 -> 32 ...
    assert spacetime_astar(grid, free[40], [free[-40]], reservations=res) == roomy
    assert roomy.expansions > 32 and len(calls) > 3
    assert [n for n, _ in calls[:-1]] == [k.GROW] * (len(calls) - 1)
    assert sum(work for _, work in calls) == roomy.expansions  # no expansion done twice
    # the room is kept for the next search, after one that grew it: that search starts afresh
    assert spacetime_astar(grid, free[40], [free[-40]], reservations=res) == roomy
