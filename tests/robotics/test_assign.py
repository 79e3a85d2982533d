"""Assignment: optimal against brute force over permutations, rectangular, unreachable pairs."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from robotics import GridMap, InvalidCellError, assign, maps
from tests.robotics.test_astar import reference_distances


@st.composite
def problems(draw):
    rows, cols = draw(st.integers(2, 10)), draw(st.integers(2, 10))
    density = draw(st.sampled_from([0.0, 0.2, 0.4]))
    noise = draw(hnp.arrays(np.float64, (rows, cols), elements=st.floats(0, 1)))
    blocked = noise < density
    free = [tuple(map(int, c)) for c in np.argwhere(~blocked)]
    if not free:
        blocked[0, 0] = False
        free = [(0, 0)]
    cell = st.sampled_from(free)
    starts = draw(st.lists(cell, min_size=0, max_size=4, unique=True))  # robots on distinct cells
    goals = draw(st.lists(cell, min_size=0, max_size=4))
    return GridMap(blocked), starts, goals, draw(st.booleans())


def brute_force(costs: np.ndarray) -> tuple[int, float]:
    """(most reachable pairs, least total cost among those) over every injective assignment."""
    n_robots, n_goals = costs.shape
    best = (0, 0.0)
    for k in range(min(n_robots, n_goals), 0, -1):
        for robots in itertools.combinations(range(n_robots), k):
            for goals in itertools.permutations(range(n_goals), k):
                total = sum(costs[r, g] for r, g in zip(robots, goals, strict=True))
                if math.isfinite(total) and (k > best[0] or total < best[1]):
                    best = (k, total)
        if best[0] == k:
            return best
    return best


@given(problems())
def test_assignment_is_optimal_against_brute_force(problem):
    grid, starts, goals, diagonal = problem
    result = assign(grid, starts, goals, diagonal=diagonal)
    reference = np.array([[reference_distances(grid.blocked, s, diagonal)[g] for g in goals]
                          for s in starts]).reshape(len(starts), len(goals))
    assert np.array_equal(np.isinf(result.costs), np.isinf(reference))
    assert np.allclose(result.costs[np.isfinite(reference)], reference[np.isfinite(reference)])
    n_best, cost_best = brute_force(reference)
    assert len(result) == n_best
    assert result.cost == pytest.approx(cost_best, abs=1e-9)
    assert len(set(result.values())) == len(result)  # each goal at most once
    assert all(math.isfinite(reference[r, g]) for r, g in result.items())
    assert set(result.unassigned) == set(range(len(starts))) - set(result)
    assert result.unreachable == [(int(r), int(g)) for r, g in np.argwhere(np.isinf(reference))]
    again = assign(grid, starts, goals, diagonal=diagonal)
    assert dict(again) == dict(result)


def test_rectangular_problems_leave_robots_or_goals_over():
    grid = maps.warehouse()
    starts = [(0, 0), (21, 23), (4, 5)]
    more_robots = assign(grid, starts, [(0, 1)])
    assert dict(more_robots) == {0: 0} and more_robots.unassigned == [1, 2]
    more_goals = assign(grid, starts[:1], [(21, 23), (0, 2), (5, 5)])
    assert dict(more_goals) == {0: 1} and more_goals.cost == 2


def test_unreachable_pairs_are_reported_and_never_assigned():
    grid = GridMap.from_ascii("""
        ..#..
        ..#..
    """)
    result = assign(grid, [(0, 0), (0, 4)], [(1, 0), (1, 1)])
    assert dict(result) == {0: 1} or dict(result) == {0: 0}
    assert result.unassigned == [1]
    assert result.unreachable == [(1, 0), (1, 1)]
    nothing = assign(grid, [(0, 0)], [(0, 4)])
    assert dict(nothing) == {} and nothing.unassigned == [0] and nothing.cost == 0


def test_bad_cells_name_the_robot_or_goal():
    grid = GridMap.from_ascii(".#\n..")
    with pytest.raises(InvalidCellError, match=r"start 1 \(0, 1\) is blocked"):
        assign(grid, [(0, 0), (0, 1)], [(1, 1)])
    with pytest.raises(InvalidCellError, match=r"goal 0 \(5, 5\) is off the map"):
        assign(grid, [(0, 0)], [(5, 5)])


def test_two_robots_on_one_start_are_refused_naming_both_and_the_cell() -> None:
    from robotics.errors import TaskError

    grid = GridMap.from_ascii("....\n....\n....")
    with pytest.raises(TaskError, match=r"robots 0 and 2 are both at \(1, 1\)"):
        assign(grid, [(1, 1), (0, 0), (1, 1)], [(2, 3), (1, 3), (0, 3)])
