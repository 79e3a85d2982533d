"""`has_conflicts` (the cheap existence check) agrees with `find_conflicts` on random fleets."""

from hypothesis import given
from hypothesis import strategies as st

from robotics.fleets.conflicts import find_conflicts, has_conflicts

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


@given(walks(), st.sampled_from([("vertex",), ("swap",), ("vertex", "swap"), ("vertex", "edge")]),
       st.sampled_from(["stay", "vanish"]), st.sampled_from([0, 0, 1]))
def test_has_conflicts_agrees_with_find_conflicts(paths, kinds, at_goal, clearance):
    expected = bool(find_conflicts(paths, kinds=kinds, clearance=clearance, at_goal=at_goal))
    assert has_conflicts(paths, kinds=kinds, clearance=clearance, at_goal=at_goal) == expected
