"""Reverse resumable A*: the exact breadth-first distances, asked in any order, on reused records."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from robotics import maps
from robotics.fleets.reverse import ReverseDistances
from robotics.planning.fields import padded_field
from robotics.testing import grids


@settings(max_examples=80)
@given(grids(max_size=12, density=0.35), st.data())
def test_distances_are_the_breadth_first_field_bit_for_bit(grid, data):
    free = np.flatnonzero(grid.padded_free)
    sources = data.draw(st.lists(st.sampled_from(free.tolist()), min_size=1, max_size=3))
    towards = data.draw(st.lists(st.sampled_from(free.tolist()), min_size=len(sources),
                                 max_size=len(sources)))
    asked = data.draw(st.lists(st.tuples(st.integers(0, len(sources) - 1),
                                         st.integers(0, grid.padded_free.size - 1)),
                               max_size=40))
    for _ in range(2):  # the second time on the record the first one left clean
        with ReverseDistances(grid, np.array(sources), np.array(towards)) as rev:
            for k, v in asked:
                want = padded_field(grid, sources[k])[v]
                assert rev.distance(k, v) == want or (np.isinf(want) and
                                                      np.isinf(rev.distance(k, v)))


def test_a_distance_towards_its_aim_searches_a_corridor_not_a_disk():
    grid = maps.random_warehouse(200, 200, seed=3)
    free = grid.free_cells()
    source, aim = grid.cell_index(free[100]), grid.cell_index(free[100 + 60])
    with ReverseDistances(grid, np.array([source]), np.array([aim])) as rev:
        assert rev.distance(0, aim) == padded_field(grid, source)[aim]
        touched = int(rev.record[-1][0, 1])
    d = padded_field(grid, source)[aim]
    assert d > 30 and touched < 8 * d < 2 * d * d  # a breadth-first search takes ~2 d^2 cells


@settings(max_examples=80)
@given(grids(max_size=12, density=0.35), st.data())
def test_the_space_time_search_reads_as_final_only_the_exact_distances(grid, data):
    """What `spacetime_kernels._final_distance` answers without searching on is the exact
    distance; any other cell it sends on to the search (-1.0)."""
    from robotics.fleets.spacetime_kernels import _final_distance

    free = np.flatnonzero(grid.padded_free)
    source, aim = data.draw(st.sampled_from(free.tolist())), data.draw(st.sampled_from(free.tolist()))
    asked = data.draw(st.lists(st.sampled_from(free.tolist()), max_size=6))
    want = padded_field(grid, source)
    with ReverseDistances(grid, np.array([source]), np.array([aim])) as rev:
        for v in asked:
            rev.distance(0, v)
        g, state = rev.record[0], rev.record[1]
        for v in free.tolist():
            known = _final_distance(False, g, state, 0, v)
            assert known == -1.0 or known == want[v]
