"""`has_conflicts` (the cheap existence check) agrees with `find_conflicts` on random fleets."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotics.fleets.conflicts import KINDS, SMALL_FLEET, find_conflicts, has_conflicts

cells = st.tuples(st.integers(0, 3), st.integers(0, 3))


@st.composite
def walks(draw):
    """Short random walks on a 4x4 floor (steps of one cell or waits), so conflicts are common."""
    n = draw(st.integers(1, 6))
    out = {}
    for i in range(n):
        cell = draw(cells)
        path = [cell]
        for _ in range(draw(st.integers(0, 8))):
            dr, dc = draw(st.sampled_from([(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)]))
            cell = (min(max(cell[0] + dr, 0), 3), min(max(cell[1] + dc, 0), 3))
            path.append(cell)
        out[f"r{i}"] = path
    return out


@settings(max_examples=200)
@given(walks(), st.lists(st.sampled_from(KINDS), unique=True),
       st.sampled_from(["stay", "vanish"]), st.sampled_from([0, 0, 1]))
def test_has_conflicts_agrees_with_find_conflicts(paths, kinds, at_goal, clearance):
    expected = bool(find_conflicts(paths, kinds=kinds, clearance=clearance, at_goal=at_goal))
    assert has_conflicts(paths, kinds=kinds, clearance=clearance, at_goal=at_goal) == expected


def test_has_conflicts_defaults_are_find_conflicts_defaults():
    near = {"a": [(0, 0)], "b": [(1, 1)]}  # 8-adjacent: a conflict only with clearance 1
    assert not has_conflicts(near) and has_conflicts(near, clearance=1)
    passes = {"a": [(0, 0), (0, 1)], "b": [(2, 1), (1, 1), (0, 1)]}  # b reaches a's goal later
    assert has_conflicts(passes) and not has_conflicts(passes, at_goal="vanish")


#: (paths, kinds, at_goal, expected): each is a conflict only of the kinds it names, or a near
#: miss, so answering for the wrong kinds, options or times shows
CASES = [
    # the same edge, the same way: an edge conflict, and vertex conflicts at both ends
    ({"a": [(0, 0), (0, 1)], "b": [(0, 0), (0, 1)]}, ("edge",), "stay", True),
    ({"a": [(0, 0), (0, 1)], "b": [(0, 0), (0, 1)]}, ("swap",), "stay", False),
    # a swap: swap and following only
    ({"a": [(0, 0), (0, 1)], "b": [(0, 1), (0, 0)]}, ("swap",), "stay", True),
    ({"a": [(0, 0), (0, 1)], "b": [(0, 1), (0, 0)]}, ("vertex", "swap"), "vanish", True),
    ({"a": [(0, 0), (0, 1)], "b": [(0, 1), (0, 0)]}, ("vertex",), "stay", False),
    ({"a": [(0, 0), (0, 1)], "b": [(0, 1), (0, 0)]}, ("edge",), "stay", False),
    ({"a": [(0, 0), (0, 1)], "b": [(0, 1), (0, 0)]}, ("following",), "stay", True),
    # a swap late in long paths, after waits (the moves' times must line up)
    ({"a": [(0, 0)] * 3 + [(0, 1)], "b": [(0, 1)] * 3 + [(0, 0)]}, ("swap",), "stay", True),
    ({"a": [(0, 0)] * 3 + [(0, 1)], "b": [(0, 1)] * 2 + [(0, 0)] * 2}, ("swap",), "stay", False),
    # a follows b into the cell b leaves: following only
    ({"a": [(0, 0), (0, 1)], "b": [(0, 1), (0, 2)]}, ("following",), "stay", True),
    ({"a": [(0, 0), (0, 1)], "b": [(0, 1), (0, 2)]}, ("vertex", "swap", "edge"), "stay", False),
    # two robots waiting together: vertex, but no edge
    ({"a": [(0, 0)] * 2, "b": [(0, 0)] * 2}, ("edge",), "stay", False),
    ({"a": [(0, 0)] * 2, "b": [(0, 0)] * 2}, ("vertex",), "vanish", True),
    # a parks on (0, 1) at t = 2; b is there at t = 1 (before: no conflict), t = 3 (after)
    ({"a": [(0, 3), (0, 2), (0, 1)], "b": [(1, 1), (0, 1), (1, 1)]}, ("vertex",), "stay", False),
    ({"a": [(0, 3), (0, 2), (0, 1)], "b": [(1, 1)] * 3 + [(0, 1), (1, 1)]}, ("vertex",), "stay", True),
    ({"a": [(0, 3), (0, 2), (0, 1)], "b": [(1, 1)] * 3 + [(0, 1), (1, 1)]}, ("vertex",), "vanish", False),
    ({"a": [(0, 3), (0, 2), (0, 1)], "b": [(1, 1)] * 5 + [(0, 1)]}, ("vertex",), "stay", True),
    # the robot that parks first is listed second, and later (index 1 != its arrival time)
    ({"b": [(1, 1)] * 4 + [(0, 1), (1, 1)], "a": [(0, 1)]}, ("vertex",), "stay", True),
    ({"b": [(1, 1), (0, 1), (1, 1)], "a": [(0, 2)] * 2 + [(0, 1)]}, ("vertex",), "stay", False),
    # both park on one cell, at different times
    ({"a": [(0, 0), (0, 1)], "b": [(2, 1), (1, 1), (1, 1), (0, 1)]}, ("vertex",), "stay", True),
    ({"b": [(0, 0), (0, 1)], "a": [(2, 1), (1, 1), (1, 1), (0, 1)]}, ("vertex",), "stay", True),
    ({"a": [(0, 0), (0, 1)], "b": [(2, 1), (1, 1), (1, 1), (0, 1)]}, ("vertex",), "vanish", False),
]


@pytest.mark.parametrize(("paths", "kinds", "at_goal", "expected"), CASES)
def test_has_conflicts_on_cases_of_each_kind(paths, kinds, at_goal, expected):
    assert bool(find_conflicts(paths, kinds=kinds, at_goal=at_goal)) == expected
    assert has_conflicts(paths, kinds=kinds, at_goal=at_goal) == expected
    many = {**paths, **{f"idle{i}": [(9, i)] for i in range(SMALL_FLEET)}}  # the vectorised way
    assert has_conflicts(many, kinds=kinds, at_goal=at_goal) == expected
