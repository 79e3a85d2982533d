"""Small searches that report only the pairs they settle (`sparse_costs`): exact where they
settle a pair, at least the nearest ones, the listed ones, and a true lower bound elsewhere."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotics import GridMap, OptionError
from robotics.planning.fields import field_matrix, sparse_costs
from robotics.testing import grids


def _settled(sources: np.ndarray, out: tuple) -> dict[tuple[int, int], float]:
    s, t, c, _ = out
    found: dict[tuple[int, int], float] = {}
    for k, j, cost in zip(s.tolist(), t.tolist(), c.tolist(), strict=True):
        assert (k, j) not in found  # each settled pair once
        found[(k, j)] = cost
    return found


@settings(max_examples=150)
@given(grids(max_size=12, density=0.35), st.data(), st.booleans(), st.integers(1, 5))
def test_nearest_searches_settle_the_nearest_exactly_and_bound_the_rest(
        grid: GridMap, data: st.DataObject, diagonal: bool, count: int) -> None:
    free = [grid.index_of(c) for c in grid.free_cells()]
    sources = np.array(data.draw(st.lists(st.sampled_from(free), min_size=1, max_size=5)))
    targets = np.array(data.draw(st.lists(st.sampled_from(free), min_size=1, max_size=9)))
    exact = field_matrix(grid, sources, targets, diagonal=diagonal)  # targets x sources
    out = sparse_costs(grid, sources, targets, counts=np.full(sources.size, count),
                       diagonal=diagonal)
    found = _settled(sources, out)
    bounds = out[3]
    for k in range(sources.size):
        mine = {j: c for (kk, j), c in found.items() if kk == k}
        assert all(c == exact[j, k] for j, c in mine.items())
        cells = {int(targets[j]) for j in mine}
        reachable = {int(t) for t, d in zip(targets, exact[:, k], strict=True) if np.isfinite(d)}
        assert len(cells) >= min(count, len(reachable))
        # duplicates of a settled cell are settled too; the rest are no nearer than the bound
        assert all(j in mine for j in range(targets.size) if int(targets[j]) in cells)
        assert all(c <= bounds[k] for c in mine.values())
        assert all(exact[j, k] >= bounds[k] for j in range(targets.size) if j not in mine)


@settings(max_examples=100)
@given(grids(max_size=12, density=0.35), st.data(), st.booleans())
def test_listed_searches_settle_every_listed_target_exactly(
        grid: GridMap, data: st.DataObject, diagonal: bool) -> None:
    free = [grid.index_of(c) for c in grid.free_cells()]
    sources = np.array(data.draw(st.lists(st.sampled_from(free), min_size=1, max_size=4)))
    targets = np.array(data.draw(st.lists(st.sampled_from(free), min_size=1, max_size=8)))
    exact = field_matrix(grid, sources, targets, diagonal=diagonal)
    listed = [np.array(data.draw(st.lists(st.integers(0, targets.size - 1), max_size=4)),
                       dtype=np.int64) for _ in sources]
    out = sparse_costs(grid, sources, targets, listed=listed, diagonal=diagonal)
    found = _settled(sources, out)
    for k in range(sources.size):
        for j in listed[k]:
            if np.isfinite(exact[j, k]):
                assert found[(k, int(j))] == exact[j, k]
        assert all(c == exact[j, kk] for (kk, j), c in found.items() if kk == k)
        assert all(exact[j, k] >= out[3][k] for j in range(targets.size) if (k, j) not in found)


def test_sparse_costs_need_counts_or_listed_targets() -> None:
    grid = GridMap.from_ascii("...")
    with pytest.raises(OptionError, match="counts or listed"):
        sparse_costs(grid, np.array([grid.index_of((0, 0))]), np.array([grid.index_of((0, 2))]))
