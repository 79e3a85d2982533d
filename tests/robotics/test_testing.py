"""robotics.testing: the strategies produce what they promise; the assert names every conflict."""

from __future__ import annotations

from collections import deque

import pytest
from hypothesis import given, settings

from robotics import GridMap, Robot, Scenario, maps
from robotics.testing import assert_fleet_safe, fleets, grids


def reachable(grid, start):
    """Cells 4-connected to start (plain BFS, independent of the package)."""
    seen, todo = {start}, deque([start])
    while todo:
        r, c = todo.popleft()
        for nxt in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
            if grid.is_free(nxt) and nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


@settings(max_examples=60)
@given(grids(min_size=2, max_size=6, density=0.5, min_free=3))
def test_grids_respect_size_density_and_free_cells(grid):
    assert isinstance(grid, GridMap)
    assert 2 <= grid.rows <= 6 and 2 <= grid.cols <= 6
    assert grid.blocked.sum() <= int(0.5 * grid.rows * grid.cols)
    assert (~grid.blocked).sum() >= 3


@settings(max_examples=60)
@given(fleets(min_robots=2, max_robots=3, max_waypoints=3, max_dwell=1))
def test_fleets_have_distinct_starts_goals_and_reachable_waypoints(scenario):
    assert isinstance(scenario, Scenario)
    robots = scenario.robots
    assert 2 <= len(robots) <= 3
    assert len({r.start for r in robots}) == len(robots)
    assert len({r.goal for r in robots}) == len(robots)
    for robot in robots:
        assert 1 <= len(robot.waypoints) <= 3 and 0 <= robot.dwell <= 1
        assert set(robot.waypoints) <= reachable(scenario.grid, robot.start)


@settings(max_examples=40)
@given(fleets(well_formed=True, max_robots=3))
def test_well_formed_fleets_avoid_the_others_endpoints(scenario):
    for robot in scenario.robots:
        others = {c for r in scenario.robots if r is not robot for c in (r.start, r.goal)}
        blocked = scenario.grid.blocked.copy()
        for r, c in others:
            blocked[r, c] = True
        assert set(robot.waypoints) <= reachable(GridMap(blocked), robot.start)


ROOM = maps.room()


@settings(max_examples=10)
@given(fleets(grid=ROOM, min_robots=4, max_robots=4))
def test_fleets_on_a_given_grid(scenario):
    assert scenario.grid is ROOM and len(scenario.robots) == 4
    assert all(ROOM.is_free(c) for r in scenario.robots for c in (r.start, *r.waypoints))


def test_assert_fleet_safe_names_robots_time_cells_and_kind():
    paths = {
        "r1": [(0, 0), (0, 1), (0, 2)],
        "r2": [(0, 1), (0, 0), (1, 0)],
        "r3": [(2, 2), (1, 2), (0, 2)],
    }
    with pytest.raises(AssertionError) as info:
        assert_fleet_safe(paths)
    text = str(info.value)
    assert "2 conflicts among 3 robots" in text
    assert "swap conflict between 'r1' and 'r2' at t=0, cells (0, 0), (0, 1)" in text
    assert "vertex conflict between 'r1' and 'r3' at t=2, cells (0, 2), (0, 2)" in text
    assert_fleet_safe(paths, kinds=("edge",))  # no edge conflict: passes
    with pytest.raises(AssertionError, match="following conflict between 'r1' and 'r3'"):
        assert_fleet_safe(
            {"r1": [(0, 0), (0, 1)], "r3": [(0, 1), (0, 2)]}, kinds=("following",)
        )


def test_assert_fleet_safe_passes_a_repaired_plan():
    scenario = Scenario(
        maps.room(), [Robot("a", (5, 0), [(5, 8)]), Robot("b", (1, 4), [(9, 4)])]
    )
    with pytest.raises(AssertionError):
        assert_fleet_safe(scenario.plan().paths)
    assert_fleet_safe(scenario.plan(repair=True).paths)


def test_a_failing_assert_fleet_safe_shows_the_users_frame_not_the_helpers(tmp_path):
    import subprocess
    import sys

    (tmp_path / "test_user.py").write_text(
        "from robotics.testing import assert_fleet_safe\n\n"
        "def test_my_fleet(fleet_verifier):\n"
        "    paths = {'a': [(0, 0), (0, 1)], 'b': [(0, 2), (0, 1)]}\n"
        "    fleet_verifier.assert_safe(paths)  # the user's line\n\n"
        "def test_direct():\n"
        "    assert_fleet_safe({'a': [(0, 0), (0, 1)], 'b': [(0, 1), (0, 0)]})  # direct\n")
    done = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "--tb=long",
                           str(tmp_path / "test_user.py")], capture_output=True, text=True,
                          cwd=tmp_path, timeout=300)
    assert done.returncode == 1, done.stdout
    assert "2 failed" in done.stdout
    assert "# the user's line" in done.stdout and "# direct" in done.stdout
    assert "vertex conflict between 'a' and 'b' at t=1" in done.stdout
    assert "swap conflict between 'a' and 'b' at t=0" in done.stdout
    assert "robotics/testing.py" not in done.stdout and "pytest_plugin.py" not in done.stdout
