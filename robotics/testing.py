"""Helpers for test suites: hypothesis strategies for grids and fleets, and a fleet-safety assert.

```python
from hypothesis import given
from robotics.testing import assert_fleet_safe, fleets

@given(fleets(well_formed=True))
def test_my_planner_is_safe(scenario):
    assert_fleet_safe(my_planner(scenario).paths)
```
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from scipy import ndimage

from robotics.fleets.conflicts import find_conflicts
from robotics.fleets.fleet import Robot, Scenario
from robotics.planning.grid import Cell, GridMap
from robotics.wording import plural


@st.composite
def grids(
    draw: st.DrawFn,
    min_size: int = 3,
    max_size: int = 10,
    density: float = 0.25,
    min_free: int = 2,
) -> GridMap:
    """A `GridMap` of ``min_size..max_size`` rows and columns.

    At most a fraction ``density`` of the cells is blocked (hypothesis shrinks towards fewer),
    and at least ``min_free`` cells stay free.
    """
    rows = draw(st.integers(min_size, max_size))
    cols = draw(st.integers(min_size, max_size))
    n = rows * cols
    most = max(0, min(int(density * n), n - min_free))
    blocked_ids = draw(st.sets(st.integers(0, n - 1), max_size=most))
    blocked = np.zeros(n, dtype=bool)
    blocked[list(blocked_ids)] = True
    return GridMap(blocked.reshape(rows, cols), name=f"hypothesis-{rows}x{cols}")


@st.composite
def fleets(
    draw: st.DrawFn,
    grid: GridMap | None = None,
    min_robots: int = 2,
    max_robots: int = 4,
    max_waypoints: int = 2,
    max_dwell: int = 2,
    well_formed: bool = False,
) -> Scenario:
    """A `Scenario`: robots on distinct free starts with distinct final goals, every waypoint
    reachable from the robot's start.

    ``grid`` defaults to a drawn `grids()`. Each robot has 1..``max_waypoints`` waypoints (the
    last is its goal) and a dwell of 0..``max_dwell``. With ``well_formed`` every robot's
    waypoints stay reachable when the other robots' starts and goals are blocked (and are none
    of them) - the instances on which prioritised planning is complete.
    """
    if grid is None:
        grid = draw(grids(min_free=max(2, min_robots)))
    labels, _ = ndimage.label(~grid.blocked)  # 4-connected components
    free = grid.free_cells()
    assume(len(free) >= min_robots)
    n = draw(st.integers(min_robots, min(max_robots, len(free))))
    starts = draw(st.lists(st.sampled_from(free), min_size=n, max_size=n, unique=True))
    robots: list[Robot] = []
    goals: set[Cell] = set()
    for i, start in enumerate(starts):
        component = [c for c in free if labels[c] == labels[start]]
        goal_choices = [c for c in component if c not in goals]
        assume(goal_choices)
        stops = draw(st.lists(st.sampled_from(component), max_size=max_waypoints - 1))
        goal = draw(st.sampled_from(goal_choices))
        goals.add(goal)
        dwell = draw(st.integers(0, max_dwell))
        robots.append(Robot(f"r{i}", start, tuple(stops) + (goal,), dwell))
    if well_formed:
        assume(_is_well_formed(grid, robots))
    return Scenario(grid, tuple(robots), name=f"hypothesis-{len(robots)}-robots")


def _is_well_formed(grid: GridMap, robots: Sequence[Robot]) -> bool:
    """Every robot's start and waypoints lie in one component once the others' endpoints are
    blocked, and none of its waypoints is another robot's start or goal."""
    for robot in robots:
        others = {c for r in robots if r is not robot for c in (r.start, r.goal)}
        if others & set(robot.waypoints):
            return False
        blocked = grid.blocked.copy()
        for r, c in others:
            blocked[r, c] = True
        labels, _ = ndimage.label(~blocked)
        if len({labels[c] for c in (robot.start, *robot.waypoints)}) != 1:
            return False
    return True


def assert_fleet_safe(paths: Mapping[str, Sequence[Cell]], **find_conflicts_kwargs: object) -> None:
    """Raise `AssertionError` listing every conflict (kind, robots, time, cells) in ``paths``.

    Keyword arguments go to `robotics.find_conflicts` (``kinds``, ``clearance``, ``at_goal``).
    A failure is reported in the calling test's frame (``__tracebackhide__``), not in here.
    """
    __tracebackhide__ = True
    found = find_conflicts(paths, **find_conflicts_kwargs)  # type: ignore[arg-type]
    if found:
        lines = "\n".join(f"  {c}" for c in found)
        raise AssertionError(f"{plural(len(found), 'conflict')} among {plural(len(paths), 'robot')}:\n{lines}")
