"""The check of a repaired plan (`conflicts_after_replacing`) finds what `find_conflicts` finds,
and its kernel (`conflict_kernels.touches`) finds a conflict exactly when the brute-force
pairwise check has one with a replaced robot in it."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotics import FleetError, find_conflicts
from robotics.fleets import conflict_kernels as k
from robotics.fleets.conflicts import conflicts_after_replacing
from robotics.fleets.paths import TimedPaths

from .test_conflicts import ALL, brute_force, cell, random_walks

names = st.sampled_from(["a", "b", "c", "d", "e", "f"])
paths_of = st.dictionaries(names, st.lists(cell, min_size=1, max_size=9), min_size=1, max_size=6)
options = (st.lists(st.sampled_from(ALL), unique=True), st.integers(0, 2),
           st.sampled_from(["stay", "vanish"]))


@settings(max_examples=300, deadline=None)
@given(paths_of, st.data(), *options)
def test_touches_finds_a_conflict_exactly_when_a_chosen_robot_is_in_one(paths, data, kinds,
                                                                          clearance, at_goal):
    chosen = data.draw(st.lists(st.sampled_from(sorted(paths)), unique=True))
    flat = TimedPaths.of(paths)
    expected = any(set(robots) & set(chosen)
                   for _, robots, _, _ in brute_force(paths, kinds, clearance, at_goal))
    got = k.touches(np.ascontiguousarray(flat.cells[:, 0]), np.ascontiguousarray(flat.cells[:, 1]),
                    flat.offsets, np.array(sorted(flat._index[n] for n in chosen), dtype=np.int64),
                    at_goal == "stay", clearance, "vertex" in kinds, "swap" in kinds,
                    "edge" in kinds, "following" in kinds)
    assert got == expected


@settings(max_examples=300, deadline=None)
@given(paths_of, st.data(), *options)
def test_a_replaced_plan_has_the_conflicts_find_conflicts_finds(before, data, kinds, clearance,
                                                                 at_goal):
    replaced = data.draw(st.dictionaries(st.sampled_from(sorted(before)),
                                         st.lists(cell, min_size=1, max_size=12)))
    after = {**before, **replaced}
    found = find_conflicts(before, kinds=kinds, clearance=clearance, at_goal=at_goal)
    got = conflicts_after_replacing(after, found, replaced, kinds=kinds, clearance=clearance,
                                    at_goal=at_goal)
    assert got == find_conflicts(after, kinds=kinds, clearance=clearance, at_goal=at_goal)


@pytest.mark.parametrize("clearance", [0, 1])
def test_a_larger_repaired_fleet_is_checked_like_find_conflicts(clearance):
    """Walks of many robots, a few replaced by walks that avoid everyone or meet someone."""
    before = random_walks(30, 40, 30, seed=5)
    found = find_conflicts(before, kinds=ALL, clearance=clearance)
    involved = sorted({n for c in found for n in c.robots})
    far = {n: [(100 + 3 * i, 100)] * 5 for i, n in enumerate(involved)}  # alone, far away
    assert conflicts_after_replacing({**before, **far}, found, far, kinds=ALL,
                                     clearance=clearance) == []
    for name, meets in ((involved[0], involved[-1]), (involved[0], "w0")):
        met = {**far, name: before[meets][:3]}  # walks with another robot (or itself before)
        after = {**before, **met}
        assert conflicts_after_replacing(after, found, met, kinds=ALL, clearance=clearance) == \
            find_conflicts(after, kinds=ALL, clearance=clearance)


def test_a_replaced_robot_needs_a_path():
    with pytest.raises(FleetError, match="'z' was replaced but has no path"):
        conflicts_after_replacing({"a": [(0, 0)], "b": [(1, 1)]}, [], ["z"])


def touches(paths, chosen, kinds, at_goal="stay", clearance=0):
    flat = TimedPaths.of(paths)
    return k.touches(np.ascontiguousarray(flat.cells[:, 0]), np.ascontiguousarray(flat.cells[:, 1]),
                     flat.offsets, np.array([flat._index[n] for n in chosen], dtype=np.int64),
                     at_goal == "stay", clearance, "vertex" in kinds, "swap" in kinds,
                     "edge" in kinds, "following" in kinds)


@pytest.mark.parametrize(("paths", "kinds", "at_goal"), [
    # x follows a (a not chosen): x moves onto the cell a leaves
    ({"a": [(0, 1), (0, 2)], "x": [(0, 0), (0, 1)]}, ("following",), "stay"),
    # a follows x onto the cell x leaves
    ({"a": [(0, 0), (0, 1)], "x": [(0, 1), (0, 2)]}, ("following",), "vanish"),
    # a passes x's goal the very step x arrives there for good
    ({"a": [(1, 0), (0, 0), (1, 0)], "x": [(0, 0)]}, ("vertex",), "stay"),
    # x passes a's goal after a arrived there for good
    ({"a": [(0, 0)], "x": [(1, 0), (0, 0), (1, 0)]}, ("vertex",), "stay"),
    # a moves onto x's goal after x arrived, and the other way round
    ({"a": [(1, 0), (1, 0), (0, 0)], "x": [(0, 0)]}, ("following",), "stay"),
    ({"a": [(0, 0)], "x": [(1, 0), (1, 0), (0, 0)]}, ("following",), "stay"),
    # the same move at the same time, and a swap
    ({"a": [(0, 0), (0, 1)], "x": [(0, 0), (0, 1)]}, ("edge",), "vanish"),
    ({"a": [(0, 0), (0, 1)], "x": [(0, 1), (0, 0)]}, ("swap",), "vanish"),
])
def test_each_kind_is_found_from_either_robot(paths, kinds, at_goal):
    """Each conflict kind, with the chosen robot on either side of it (and not found when the
    conflict's kind is not asked for, or the robot in it not chosen)."""
    assert set(brute_force(paths, kinds, 0, at_goal))
    swapped = {"a": paths["x"], "x": paths["a"]}
    for fleet in (paths, swapped):
        assert touches({**fleet, "far": [(9, 9)]}, ["x"], kinds, at_goal)
        assert touches({**fleet, "far": [(9, 9)]}, ["a"], kinds, at_goal)
        assert not touches({**fleet, "far": [(9, 9)]}, ["far"], kinds, at_goal)
        other = tuple(kind for kind in ALL if kind not in kinds and kind != "vertex")
        assert not touches(fleet, ["x"], other, at_goal) or set(brute_force(fleet, other, 0,
                                                                              at_goal))


@settings(max_examples=300, deadline=None)
@given(paths_of, st.data(), st.sampled_from(ALL), st.sampled_from(["stay", "vanish"]))
def test_one_chosen_robot_and_one_kind(paths, data, kind, at_goal):
    chosen = data.draw(st.sampled_from(sorted(paths)))
    expected = any(chosen in robots for _, robots, _, _ in brute_force(paths, (kind,), 0, at_goal))
    assert touches(paths, [chosen], (kind,), at_goal) == expected
