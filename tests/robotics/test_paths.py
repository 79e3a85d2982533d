"""TimedPaths: the flat form of a fleet's paths is the mapping it was made from."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from robotics import FleetError, find_conflicts
from robotics.fleets.paths import PathLists, TimedPaths
from tests.robotics.test_conflicts import ALL, fleet_paths


def as_lists(mapping):
    return {n: [tuple(c) for c in np.asarray(p).tolist()] for n, p in mapping.items()}


@given(fleet_paths, st.data())
def test_flat_paths_are_the_mapping_and_replace_like_a_dict(paths, data):
    flat = TimedPaths.of(paths)
    assert list(flat) == sorted(paths) and len(flat) == len(paths)
    assert as_lists(flat) == {n: [tuple(c) for c in p] for n, p in paths.items()}
    assert PathLists(flat) == as_lists(flat)
    assert flat.lengths.tolist() == [len(paths[n]) for n in flat.names]
    new = data.draw(st.dictionaries(st.sampled_from(sorted(paths) or ["x"]),
                                    st.lists(st.tuples(st.integers(-3, 3), st.integers(-3, 3)),
                                             min_size=1, max_size=5)))
    new = {n: p for n, p in new.items() if n in paths}
    assert as_lists(flat.replaced(new)) == as_lists({**paths, **new})
    shuffled = data.draw(st.permutations(sorted(paths)))
    unsorted = TimedPaths(shuffled, np.concatenate([flat[n] for n in shuffled] or
                                                   [np.zeros((0, 2), dtype=np.int64)]),
                          np.concatenate([[0], np.cumsum([len(paths[n]) for n in shuffled])]))
    assert unsorted.by_name().names == flat.names
    assert as_lists(unsorted.by_name()) == as_lists(flat) == as_lists(unsorted)
    again = unsorted.replaced(new)  # shares the names and what was found out about their order
    assert again.by_name().names == flat.names and unsorted.by_name().names == flat.names
    assert as_lists(again.by_name()) == as_lists(flat.replaced(new))
    assert flat.replaced(new).by_name().names == flat.names
    assert find_conflicts(unsorted, kinds=ALL) == find_conflicts(paths, kinds=ALL)


@given(fleet_paths, st.data())
def test_path_lists_are_the_flat_paths_as_lists_made_when_read(paths, data):
    flat = TimedPaths.of(paths)
    lazy = PathLists(flat)
    assert lazy == as_lists(paths) and as_lists(paths) == lazy and len(lazy) == len(paths)
    assert list(lazy) == list(flat.names) and all(n in lazy for n in paths) and "?" not in lazy
    assert lazy.steps() == {n: len(p) - 1 for n, p in paths.items()}
    assert TimedPaths.of(lazy) is flat and lazy.replaced({}) is lazy
    for name in paths:
        assert lazy[name] is lazy[name]  # made once
        assert all(type(v) is int for cell in lazy[name] for v in cell)
    new = data.draw(st.dictionaries(st.sampled_from(sorted(paths) or ["x"]),
                                    st.lists(st.tuples(st.integers(-3, 3), st.integers(-3, 3)),
                                             min_size=1, max_size=5)))
    new = {n: p for n, p in new.items() if n in paths}
    changed = lazy.replaced(new)
    want = {**as_lists(paths), **new}
    assert changed == want and dict(changed.items()) == want
    assert changed.steps() == {n: len(p) - 1 for n, p in want.items()}
    assert as_lists(TimedPaths.of(changed)) == want
    assert find_conflicts(changed, kinds=ALL) == find_conflicts(want, kinds=ALL)
    assert lazy == as_lists(paths)  # the first one is unchanged
    with pytest.raises(KeyError):
        lazy["?"]
    with pytest.raises(FleetError, match="robot '\\?' has no path to replace"):
        lazy.replaced({"?": [(0, 0)]})


def test_sorted_paths_are_not_copied():
    flat = TimedPaths.of({"a": [(0, 0)], "b": [(1, 1), (1, 2)]})
    assert flat.by_name() is flat and TimedPaths.of(flat) is flat


@pytest.mark.parametrize(("names", "offsets", "message"), [
    (["a", "a"], [0, 1, 3], "two paths have one robot name"),
    ([1, "b"], [0, 1, 3], "robot name 1 is not allowed"),
    (["a", "b"], [0, 3, 3], r"offsets \[0, 3, 3\] do not split 3 cells into 2 non-empty paths"),
    (["a", "b"], [0, 1, 2], r"offsets \[0, 1, 2\] do not split 3 cells"),
    (["a", "b"], [1, 2, 3], "do not split"),
    (["a"], [0, 1, 3], "into 1 non-empty paths"),
])
def test_offsets_and_names_that_do_not_fit_are_refused(names, offsets, message):
    with pytest.raises(FleetError, match=message):
        TimedPaths(names, np.zeros((3, 2), dtype=np.int64), np.array(offsets))


def test_only_known_robots_are_replaced():
    flat = TimedPaths.of({"a": [(0, 0)]})
    with pytest.raises(FleetError, match="robot 'b' has no path to replace"):
        flat.replaced({"b": [(0, 0)]})
    with pytest.raises(FleetError, match="path of robot 'a' is empty"):
        flat.replaced({"a": []})
