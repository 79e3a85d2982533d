"""find_conflicts against an independent brute-force pairwise check, and each kind pinned."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotics import Conflict, FleetError, OptionError, find_conflicts

ALL = ("vertex", "swap", "edge", "following")


def brute_force(paths, kinds, clearance, at_goal):
    """Every pair of robots, every time step, every kind: the definitions read literally."""
    horizon = max((len(p) for p in paths.values()), default=0)

    def where(name, t):
        p = paths[name]
        if t < len(p):
            return tuple(p[t])
        return tuple(p[-1]) if at_goal == "stay" else None

    found = set()
    names = sorted(paths)
    for x, a in enumerate(names):
        for b in names[x + 1:]:
            for t in range(horizon):
                a0, b0 = where(a, t), where(b, t)
                if a0 is None or b0 is None:
                    continue
                gap = max(abs(a0[0] - b0[0]), abs(a0[1] - b0[1]))
                if "vertex" in kinds and gap <= clearance:
                    found.add(("vertex", (a, b), t, (a0, b0)))
                a1, b1 = where(a, t + 1), where(b, t + 1)
                if t + 1 >= horizon or a1 is None or b1 is None:
                    continue
                if "swap" in kinds and a0 != a1 and (a0, a1) == (b1, b0):
                    found.add(("swap", (a, b), t, (a0, a1)))
                if "edge" in kinds and a0 != a1 and (a0, a1) == (b0, b1):
                    found.add(("edge", (a, b), t, (a0, a1)))
                if "following" in kinds:
                    if a0 != a1 and a1 == b0:
                        found.add(("following", (a, b), t, (a0, a1)))
                    if b0 != b1 and b1 == a0:
                        found.add(("following", (a, b), t, (b0, b1)))
    return found


def as_tuples(conflicts):
    return [(c.kind, c.robots, c.t, c.cells) for c in conflicts]


cell = st.tuples(st.integers(-1, 3), st.integers(-2, 2))  # a small area: many conflicts
fleet_paths = st.dictionaries(
    st.text(alphabet="abXY_", min_size=1, max_size=3),
    st.lists(cell, min_size=1, max_size=9),
    min_size=0,
    max_size=6,
)


@settings(max_examples=150)
@given(
    fleet_paths,
    st.lists(st.sampled_from(ALL), unique=True),
    st.integers(0, 2),
    st.sampled_from(["stay", "vanish"]),
)
def test_matches_brute_force(paths, kinds, clearance, at_goal):
    got = find_conflicts(paths, kinds=kinds, clearance=clearance, at_goal=at_goal)
    assert set(as_tuples(got)) == brute_force(paths, kinds, clearance, at_goal)
    assert len(set(got)) == len(got)  # every conflict once
    assert as_tuples(got) == sorted(as_tuples(got), key=lambda c: (c[2], c[0], c[1], c[3]))


@settings(max_examples=40)
@given(fleet_paths, st.sampled_from(["stay", "vanish"]))
def test_array_input_equals_list_input(paths, at_goal):
    arrays = {n: np.array(p, dtype=np.int32).reshape(-1, 2) for n, p in paths.items()}
    assert find_conflicts(arrays, kinds=ALL, at_goal=at_goal) == find_conflicts(
        paths, kinds=ALL, at_goal=at_goal
    )


def random_walks(n, steps, side, seed):
    rng = np.random.default_rng(seed)
    moves = np.array([[0, 0], [0, 1], [0, -1], [1, 0], [-1, 0]])
    pos = rng.integers(0, side, (n, 1, 2)) + np.cumsum(moves[rng.integers(0, 5, (n, steps))], 1)
    return {f"w{i}": [tuple(c) for c in np.clip(pos[i], 0, side - 1).tolist()] for i in range(n)}


@pytest.mark.parametrize("clearance", [0, 1])
def test_larger_fleet_matches_brute_force(clearance):
    paths = random_walks(25, 40, 8, seed=3)
    got = find_conflicts(paths, kinds=ALL, clearance=clearance)
    assert len(got) > 50
    assert set(as_tuples(got)) == brute_force(paths, ALL, clearance, "stay")


def test_more_conflicts_than_the_first_buffer_holds_are_all_found():
    # 60 robots through one cell and on to their own: far more conflicts than the 1,024 rows
    # the search first makes room for (it runs again with room for all)
    paths = {f"r{i:02d}": [(0, 0)] * (2 + i % 3) + [(1, i)] for i in range(60)}
    got = find_conflicts(paths, kinds=ALL)
    assert len(got) > 2 * 1024
    assert as_tuples(got) == sorted(brute_force(paths, ALL, 0, "stay"),
                                    key=lambda c: (c[2], c[0], c[1], c[3]))


def test_vertex_conflict():
    paths = {"b": [(0, 0), (0, 1)], "a": [(0, 2), (0, 1)]}
    assert find_conflicts(paths) == [Conflict("vertex", ("a", "b"), 1, ((0, 1), (0, 1)))]


def test_swap_conflict_reports_the_first_robots_move():
    paths = {"a": [(0, 0), (0, 1)], "b": [(0, 1), (0, 0)]}
    assert find_conflicts(paths) == [Conflict("swap", ("a", "b"), 0, ((0, 0), (0, 1)))]
    # a swap is also two following conflicts, one per direction
    follow = find_conflicts(paths, kinds=("following",))
    assert [c.cells for c in follow] == [((0, 0), (0, 1)), ((0, 1), (0, 0))]


def test_edge_conflict_is_same_direction_same_step():
    paths = {"a": [(0, 0), (0, 1)], "b": [(0, 0), (0, 1)], "c": [(1, 0), (1, 0)]}
    found = find_conflicts(paths, kinds=("edge", "vertex"))
    assert as_tuples(found) == [
        ("edge", ("a", "b"), 0, ((0, 0), (0, 1))),
        ("vertex", ("a", "b"), 0, ((0, 0), (0, 0))),
        ("vertex", ("a", "b"), 1, ((0, 1), (0, 1))),
    ]
    # waiting together is no edge conflict
    assert find_conflicts({"a": [(0, 0)] * 2, "b": [(0, 0)] * 2}, kinds=("edge",)) == []


def test_following_conflict_names_the_followers_move():
    # b leaves (0, 1) as a enters it: no vertex conflict, but a follows b
    paths = {"a": [(0, 0), (0, 1), (0, 2)], "b": [(0, 1), (0, 2), (0, 3)]}
    assert find_conflicts(paths, kinds=("vertex", "swap", "edge")) == []
    assert as_tuples(find_conflicts(paths, kinds=("following",))) == [
        ("following", ("a", "b"), 0, ((0, 0), (0, 1))),
        ("following", ("a", "b"), 1, ((0, 1), (0, 2))),
    ]


def test_clearance_is_chebyshev():
    paths = {"a": [(0, 0)], "b": [(1, 1)], "c": [(0, 2)]}
    assert find_conflicts(paths) == []
    assert as_tuples(find_conflicts(paths, clearance=1)) == [
        ("vertex", ("a", "b"), 0, ((0, 0), (1, 1))),
        ("vertex", ("b", "c"), 0, ((1, 1), (0, 2))),
    ]
    assert len(find_conflicts(paths, clearance=2)) == 3


def test_stay_and_vanish():
    # a arrives at (0, 2) at t=2; b passes there at t=4
    paths = {"a": [(0, 0), (0, 1), (0, 2)], "b": [(2, 2), (2, 2), (2, 2), (1, 2), (0, 2)]}
    assert as_tuples(find_conflicts(paths)) == [("vertex", ("a", "b"), 4, ((0, 2), (0, 2)))]
    assert find_conflicts(paths, at_goal="vanish") == []


def test_every_conflict_not_only_the_first():
    paths = {"a": [(0, 0)] * 5, "b": [(0, 0)] * 5}
    assert [c.t for c in find_conflicts(paths)] == [0, 1, 2, 3, 4]


def test_conflict_text_names_everything():
    text = str(Conflict("swap", ("r1", "r2"), 7, ((1, 2), (1, 3))))
    assert text == "swap conflict between 'r1' and 'r2' at t=7, cells (1, 2), (1, 3)"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kinds": ("vertex", "cycle")},
         "unknown conflict kind 'cycle'; allowed: vertex, swap, edge, following"),
        ({"clearance": -1}, "clearance -1 is not allowed; expected an integer >= 0"),
        ({"clearance": 1.5}, "clearance 1.5 is not allowed"),
        ({"clearance": True}, "clearance True is not allowed"),
        ({"at_goal": "park"}, "at_goal 'park' is not allowed; expected 'stay' or 'vanish'"),
    ],
)
def test_bad_options(kwargs, message):
    with pytest.raises(OptionError, match=message):
        find_conflicts({"a": [(0, 0)], "b": [(0, 1)]}, **kwargs)


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ([], "empty"),
        ([(0, 0), (0, 1, 2)], "pairs of integers"),
        ([(0, 0.5)], "pairs of integers"),
        ([(0, "x")], "not a sequence of"),
        (np.zeros((3, 3), dtype=int), r"an array of shape \(3, 3\) and dtype int64; expected "
                                      r"integers of shape \(steps, 2\)"),
        (np.zeros((3, 2)), "dtype float64"),
        (np.zeros(4, dtype=int), r"shape \(4,\)"),
    ],
)
def test_bad_paths_name_the_robot(path, message):
    with pytest.raises(FleetError, match=message) as info:
        find_conflicts({"good": [(0, 0)], "bad": path})
    assert "'bad'" in str(info.value)


@pytest.mark.parametrize("far", [10**6, 30_000, 1_220_000_000, 2**40])
def test_cells_any_distance_apart_match_brute_force(far):
    # no packing of cells into keys: cells a million or 2**40 apart are compared as they are
    paths = {
        "a": [(0, 0), (0, 1), (far, far), (far, far + 1)],
        "b": [(0, 1), (0, 0), (far, far + 1), (far, far)],
        "c": [(0, 0), (0, 1), (0, 1), (far, far)],
        "d": [(-far, far), (-far, far)],
    }
    got = find_conflicts(paths, kinds=ALL, clearance=1)
    assert set(as_tuples(got)) == brute_force(paths, ALL, 1, "stay")
    assert {c.kind for c in got} == {"vertex", "swap", "edge", "following"}


def test_paths_must_be_a_mapping_of_names():
    with pytest.raises(FleetError, match=r"paths \[\('a', \[\(0, 0\)\]\)\] are not a mapping of "
                                         "robot name to cells"):
        find_conflicts([("a", [(0, 0)])])
    with pytest.raises(FleetError, match="robot name 1 is not allowed; allowed: a string"):
        find_conflicts({"a": [(0, 0)], 1: [(0, 0)]})


@pytest.mark.parametrize("as_array", [False, True])
def test_conflict_cells_are_int_pairs(as_array):
    paths = {"a": [(0, 0), (0, 1)], "b": [(0, 1), (0, 0)], "c": [(0, 1), (0, 1)]}
    if as_array:
        paths = {n: np.array(p, dtype=np.int16) for n, p in paths.items()}
    found = find_conflicts(paths, kinds=ALL)
    assert found and all(type(v) is int for c in found for cell in c.cells for v in cell)
    assert str(found[0]) == "following conflict between 'a' and 'b' at t=0, cells (0, 0), (0, 1)"


def test_long_paths_over_a_wide_area_are_checked():
    # 900,000 steps each over a million x million area: two random walks that meet once
    rng = np.random.default_rng(1)
    paths = {n: rng.integers(0, 10**6, (900_000, 2)) for n in ("a", "b")}
    paths["b"][123_456] = paths["a"][123_456]
    paths["b"][500_000:500_002] = paths["a"][500_000:500_002][::-1]
    got = find_conflicts(paths, kinds=("vertex", "swap"))
    cell = tuple(paths["a"][123_456].tolist())
    move = tuple(map(tuple, paths["a"][500_000:500_002].tolist()))
    assert as_tuples(got) == [("vertex", ("a", "b"), 123_456, (cell, cell)),
                              ("swap", ("a", "b"), 500_000, move)]


@pytest.mark.parametrize("paths", [
    {"a": [(-1, 0)] * 2, "b": [(0, 1)] * 2},  # rows start below the columns
    {"a": [(0, -1)] * 2, "b": [(1, 0)] * 2},  # columns start below the rows
    {"a": [(-5, 3), (-4, 3), (-3, 3)], "b": [(-3, 3), (-4, 3), (-5, 3)], "c": [(2, -7)] * 3},
])
@pytest.mark.parametrize("clearance", [0, 1])
def test_cells_anywhere_on_the_plane_match_brute_force(paths, clearance):
    got = find_conflicts(paths, kinds=ALL, clearance=clearance)
    assert set(as_tuples(got)) == brute_force(paths, ALL, clearance, "stay")
