"""Exact distance fields: identical to independent references (plain BFS, heap Dijkstra)."""

from __future__ import annotations

import heapq
import math
from collections import deque
from unittest import mock

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from robotics import GridMap, InvalidCellError, OptionError, maps
from robotics.planning import fields
from robotics.planning.fields import (
    best_pairs_below,
    bound_matrix,
    component_labels,
    distance_field,
    field_matrix,
    map_landmarks,
    pair_bounds,
    pairs_below,
)
from robotics.testing import grids

SQRT2 = math.sqrt(2)


def python_bfs(grid: GridMap, source: tuple[int, int]) -> np.ndarray:
    """4-connected step counts by a plain breadth-first search (the textbook one)."""
    dist = np.full(grid.shape, np.inf)
    dist[source] = 0.0
    queue = deque([source])
    while queue:
        r, c = queue.popleft()
        for nr, nc in ((r - 1, c), (r, c + 1), (r + 1, c), (r, c - 1)):
            if grid.is_free((nr, nc)) and dist[nr, nc] == np.inf:
                dist[nr, nc] = dist[r, c] + 1.0
                queue.append((nr, nc))
    return dist


def python_dijkstra(grid: GridMap, source: tuple[int, int]) -> np.ndarray:
    """Octile costs by a heap Dijkstra in float64 (g = g[u] + cost, no corner cutting)."""
    dist = np.full(grid.shape, np.inf)
    dist[source] = 0.0
    heap = [(0.0, source)]
    done = np.zeros(grid.shape, dtype=bool)
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if done[r, c]:
            continue
        done[r, c] = True
        for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1)):
            v = (r + dr, c + dc)
            if not grid.is_free(v):
                continue
            if dr and dc and not (grid.is_free((r + dr, c)) and grid.is_free((r, c + dc))):
                continue
            nd = d + (SQRT2 if dr and dc else 1.0)
            if nd < dist[v]:
                dist[v] = nd
                heapq.heappush(heap, (nd, v))
    return dist


@st.composite
def grid_and_source(draw: st.DrawFn) -> tuple[GridMap, tuple[int, int]]:
    grid = draw(grids(max_size=14, density=0.4))
    return grid, draw(st.sampled_from(grid.free_cells()))


@given(grid_and_source())
def test_4_connected_field_is_the_plain_bfs(case: tuple[GridMap, tuple[int, int]]) -> None:
    grid, source = case
    assert np.array_equal(distance_field(grid, source), python_bfs(grid, source))


@given(grid_and_source())
def test_octile_field_is_the_heap_dijkstra_bit_for_bit(
        case: tuple[GridMap, tuple[int, int]]) -> None:
    grid, source = case
    assert np.array_equal(distance_field(grid, source, diagonal=True),
                          python_dijkstra(grid, source))


@pytest.mark.parametrize("diagonal", [False, True])
def test_warehouse_fields_match_the_references(diagonal: bool) -> None:
    grid = maps.random_warehouse(60, 80, seed=3, clutter=0.05)
    reference = python_dijkstra if diagonal else python_bfs
    for source in grid.free_cells()[::397]:
        assert np.array_equal(distance_field(grid, source, diagonal=diagonal),
                              reference(grid, source))


@given(grids(max_size=12, density=0.4), st.data(), st.booleans(), st.integers(1, 3),
       st.sampled_from([0, 10**9]))
def test_field_matrix_is_the_fields_at_the_targets(
        grid: GridMap, data: st.DataObject, diagonal: bool, workers: int, parallel_min: int) -> None:
    """On the parallel kernel (threshold 0) and the one-thread one (small matrices) alike."""
    free = grid.free_cells()
    sources = data.draw(st.lists(st.sampled_from(free), min_size=1, max_size=6))
    targets = data.draw(st.lists(st.sampled_from(free), min_size=1, max_size=6))
    with mock.patch.object(fields, "PARALLEL_MIN_CELLS", parallel_min):
        out = field_matrix(grid, np.array([grid.index_of(s) for s in sources]),
                           np.array([grid.index_of(t) for t in targets]),
                           diagonal=diagonal, workers=workers)
    for j, s in enumerate(sources):
        field = distance_field(grid, s, diagonal=diagonal)
        assert np.array_equal(out[:, j], [field[t] for t in targets])


def test_a_second_search_starts_clean() -> None:
    """The workspace is reset between searches: a search from a cell in another component
    must not see the previous search's costs."""
    grid = GridMap.from_ascii("""
        ..#..
        ..#..
    """)
    out = field_matrix(grid, np.array([grid.index_of((0, 0)), grid.index_of((0, 4)),
                                       grid.index_of((1, 1))]),
                       np.array([grid.index_of((1, 0)), grid.index_of((1, 4))]), workers=1)
    assert out.tolist() == [[1.0, np.inf, 1.0], [np.inf, 1.0, np.inf]]


def test_unreachable_and_blocked_cells_are_inf() -> None:
    grid = GridMap.from_ascii("""
        .#.
        ##.
    """)
    assert distance_field(grid, (0, 2)).tolist() == [[np.inf, np.inf, 0.0],
                                                     [np.inf, np.inf, 1.0]]


def test_bad_source_and_workers_are_typed_errors() -> None:
    grid = GridMap.from_ascii("..#")
    with pytest.raises(InvalidCellError, match=r"source \(0, 2\) is blocked"):
        distance_field(grid, (0, 2))
    with pytest.raises(OptionError, match="workers 0"):
        field_matrix(grid, np.array([grid.index_of((0, 0))]), np.array([grid.index_of((0, 1))]),
                     workers=0)


def _one_component(grid: GridMap, cells: list) -> list:
    """The cells in the component of the first one."""
    labels = component_labels(grid)
    return [c for c in cells if labels[c] == labels[cells[0]]]


@given(grids(max_size=14, density=0.4), st.data(), st.booleans())
def test_bounds_lie_between_the_heuristic_and_the_exact_cost(
        grid: GridMap, data: st.DataObject, diagonal: bool) -> None:
    free = grid.free_cells()
    cells = st.lists(st.sampled_from(free), min_size=1, max_size=6)
    first = data.draw(cells)
    sources = _one_component(grid, first)
    targets = _one_component(grid, sources[:1] + data.draw(cells))
    landmarks = _one_component(grid, sources[:1] + data.draw(cells))
    exact = np.array([[distance_field(grid, a, diagonal=diagonal)[b] for b in targets]
                      for a in sources])
    fields_at = [distance_field(grid, lm, diagonal=diagonal) for lm in landmarks]
    at_s = np.array([[f[a] for f in fields_at] for a in sources])
    at_t = np.array([[f[b] for f in fields_at] for b in targets])
    huge_s, huge_t = np.full(len(sources), 1e9), np.zeros(len(targets))
    floor_s, floor_t = np.zeros(len(sources)), np.zeros(len(targets))

    def bounds(at_sources: np.ndarray, at_targets: np.ndarray) -> np.ndarray:
        i, j, b = pairs_below(np.array(sources), np.array(targets), huge_s, huge_t,
                              floor_sources=floor_s, floor_targets=floor_t,
                              at_sources=at_sources, at_targets=at_targets, diagonal=diagonal)
        out = np.full(exact.shape, np.nan)
        out[i, j] = b
        return out

    base = bounds(np.zeros((len(sources), 0)), np.zeros((len(targets), 0)))
    bound = bounds(at_s, at_t)
    assert not np.isnan(base).any() and not np.isnan(bound).any()  # every pair is below 1e9
    assert np.all(base <= exact + 1e-9)
    assert np.all(bound >= base)
    assert np.all(bound <= exact + 1e-9)
    for j, b in enumerate(targets):  # a landmark on the target makes the bound exact
        if b in landmarks:
            assert np.allclose(bound[:, j], exact[:, j])


@given(grids(max_size=40, density=0.3), st.data(), st.booleans())
def test_pairs_below_are_exactly_those_whose_bound_is_below_the_limits(
        grid: GridMap, data: st.DataObject, diagonal: bool) -> None:
    free = grid.free_cells()
    cells = st.lists(st.sampled_from(free), min_size=1, max_size=12)
    sources = _one_component(grid, data.draw(cells))
    targets = _one_component(grid, sources[:1] + data.draw(cells))
    values = st.floats(0, 30, allow_nan=False)
    limit_s = np.array(data.draw(st.lists(values, min_size=len(sources), max_size=len(sources))))
    limit_t = -np.array(data.draw(st.lists(values, min_size=len(targets), max_size=len(targets))))
    floor_s = np.array(data.draw(st.lists(values, min_size=len(sources), max_size=len(sources))))
    floor_t = np.array(data.draw(st.lists(values, min_size=len(targets), max_size=len(targets))))
    none_s, none_t = np.zeros((len(sources), 0)), np.zeros((len(targets), 0))
    i, j, b = pairs_below(np.array(sources), np.array(targets), limit_s, limit_t,
                          floor_sources=floor_s, floor_targets=floor_t, at_sources=none_s,
                          at_targets=none_t, diagonal=diagonal, tol=1e-9)
    expected = {}
    for p, (sr, sc) in enumerate(sources):
        for q, (tr, tc) in enumerate(targets):
            dr, dc = abs(sr - tr), abs(sc - tc)
            grid_d = max(dr, dc) + (SQRT2 - 1) * min(dr, dc) if diagonal else dr + dc
            bound = max(floor_s[p], floor_t[q], grid_d)
            if bound < limit_s[p] + limit_t[q] - 1e-9:
                expected[(p, q)] = bound
    assert dict(zip(zip(i.tolist(), j.tolist(), strict=True), b.tolist(), strict=True)) == \
        pytest.approx(expected)


def _landmarks_at(grid: GridMap, cells: list, landmarks: list, diagonal: bool) -> np.ndarray:
    """The landmarks' exact fields at the cells, cells x landmarks."""
    fields_at = [distance_field(grid, lm, diagonal=diagonal) for lm in landmarks]
    return np.array([[f[c] for f in fields_at] for c in cells]).reshape(len(cells), -1)


def _bounded_cells(grid: GridMap, data: st.DataObject, diagonal: bool, most: int
                   ) -> tuple[list, list, np.ndarray, np.ndarray]:
    """Drawn sources and targets in one component, with drawn landmarks' fields at them."""
    cells = st.lists(st.sampled_from(grid.free_cells()), min_size=1, max_size=most)
    sources = _one_component(grid, data.draw(cells))
    targets = _one_component(grid, sources[:1] + data.draw(cells))
    landmarks = _one_component(grid, sources[:1] + data.draw(cells))
    at_s, at_t = (_landmarks_at(grid, c, landmarks, diagonal) for c in (sources, targets))
    return sources, targets, at_s, at_t


@given(grids(max_size=30, density=0.3), st.data(), st.booleans(), st.integers(1, 4))
def test_best_pairs_below_are_each_sources_pairs_most_below_but_the_known_ones(
        grid: GridMap, data: st.DataObject, diagonal: bool, best: int) -> None:
    sources, targets, at_s, at_t = _bounded_cells(grid, data, diagonal, 12)
    values = st.floats(0, 30, allow_nan=False)
    limit_s = np.array(data.draw(st.lists(values, min_size=len(sources), max_size=len(sources))))
    limit_t = -np.array(data.draw(st.lists(values, min_size=len(targets), max_size=len(targets))))
    floor_s = np.zeros(len(sources))
    floor_t = np.array(data.draw(st.lists(values, min_size=len(targets), max_size=len(targets))))
    known = [sorted(data.draw(st.sets(st.integers(0, len(targets) - 1)))) for _ in sources]
    ptr = np.concatenate([[0], np.cumsum([len(k) for k in known])])
    args = (np.array(sources), np.array(targets), limit_s, limit_t)
    kw = dict(floor_sources=floor_s, floor_targets=floor_t, at_sources=at_s, at_targets=at_t,
              diagonal=diagonal, tol=1e-9)
    i, j, b, more = best_pairs_below(*args, best=best, leave_out=(
        ptr, np.array([t for k in known for t in k], dtype=np.int64)), **kw)
    all_i, all_j, all_b = pairs_below(*args, **kw)
    below = {(p, q): x for p, q, x in zip(all_i, all_j, all_b, strict=True)
             if q not in known[p]}
    got = list(zip(i.tolist(), j.tolist(), strict=True))
    assert len(set(got)) == len(got) and all(pair in below for pair in got)
    assert b.tolist() == pytest.approx([below[pair] for pair in got])
    assert i.tolist() == sorted(i.tolist())  # by source
    for p in range(len(sources)):
        mine = [(below[(p, q)] - limit_s[p] - limit_t[q], q) for pp, q in got if pp == p]
        rest = [x - limit_s[p] - limit_t[q] for (pp, q), x in below.items()
                if pp == p and (p, q) not in got]
        assert len(mine) == min(best, len(mine) + len(rest))
        assert [r for r, _ in mine] == sorted(r for r, _ in mine)  # most below first
        assert all(r >= mine[-1][0] for r in rest)  # none left out is further below
        assert bool(more[p]) == bool(rest)


@settings(max_examples=300)
@given(grids(max_size=14, density=0.4), st.data(), st.booleans())
def test_the_bound_matrix_is_every_pairs_bound(grid: GridMap, data: st.DataObject,
                                               diagonal: bool) -> None:
    free = grid.free_cells()
    cells = st.lists(st.sampled_from(free), min_size=1, max_size=6)
    sources = _one_component(grid, data.draw(cells))
    targets = _one_component(grid, sources[:1] + data.draw(cells))
    landmarks = targets + data.draw(st.lists(st.sampled_from(sources), max_size=2))
    at_s, at_t = (_landmarks_at(grid, c, landmarks, diagonal) for c in (sources, targets))
    dense = bound_matrix(np.array(sources), np.array(targets), at_sources=at_s,
                         at_targets=at_t, diagonal=diagonal)
    i, j = np.repeat(np.arange(len(sources)), len(targets)), np.tile(np.arange(len(targets)),
                                                                     len(sources))
    each = pair_bounds(np.array(sources), np.array(targets), i, j, at_sources=at_s,
                       at_targets=at_t, diagonal=diagonal)
    assert dense.dtype == np.float64 and np.array_equal(dense.ravel(), each)
    exact = np.array([[distance_field(grid, a, diagonal=diagonal)[b] for b in targets]
                      for a in sources])
    assert np.allclose(dense, exact)  # a landmark on every target: every bound is exact


@given(grids(max_size=14, density=0.4), st.booleans())
def test_map_landmarks_are_exact_fields_kept_with_the_map(grid: GridMap, diagonal: bool) -> None:
    with mock.patch.object(fields, "MAP_LANDMARKS", 5):
        kept = map_landmarks(grid, diagonal=diagonal)
        assert map_landmarks(grid, diagonal=diagonal) is kept  # searched once per map
    assert kept.shape == (grid.padded_free.size, min(5, len(grid.free_cells())))
    reference = python_dijkstra if diagonal else python_bfs
    seen = set()
    for column in kept.T:
        inner = column.reshape(grid.rows + 2, grid.cols + 2)[1:-1, 1:-1]
        source = tuple(int(x) for x in np.argwhere(inner == 0)[0])  # the landmark itself
        seen.add(source)
        assert np.all(np.isinf(np.delete(column, np.flatnonzero(grid.padded_free))))
        np.testing.assert_allclose(inner, reference(grid, source), rtol=1e-7)
    assert len(seen) == kept.shape[1]  # distinct landmarks


@given(grids(max_size=40, density=0.3), st.data(), st.booleans(), st.integers(1, 6))
def test_nearest_pairs_are_each_sources_least_bounds_and_its_extra_target(
        grid: GridMap, data: st.DataObject, diagonal: bool, best: int) -> None:
    """Each source gets ``best`` targets (all, where fewer) none of those left out has a
    lower bound than, plus its ``extra`` target; bounds as the independent reference's."""
    sources, targets, at_s, at_t = _bounded_cells(grid, data, diagonal, 14)
    extra = data.draw(st.lists(st.integers(-1, len(targets) - 1), min_size=len(sources),
                               max_size=len(sources)))
    indptr, j, b, by_bound = fields.nearest_pairs(np.array(sources), np.array(targets), best,
                                        at_sources=at_s, at_targets=at_t,
                                        extra=np.array(extra), diagonal=diagonal)
    d = np.abs(np.array(sources)[:, None, :] - np.array(targets)[None, :, :])
    grid_d = (d.max(axis=2) + (SQRT2 - 1) * d.min(axis=2)) if diagonal else d.sum(axis=2)
    every = np.maximum(grid_d, np.abs(at_s[:, None, :] - at_t[None, :, :]).max(axis=2,
                                                                               initial=0.0))
    k = min(best, len(targets))
    assert indptr[0] == 0 and indptr[-1] == j.size == b.size
    for p in range(len(sources)):
        mine = j[indptr[p]:indptr[p + 1]].tolist()
        assert mine == sorted(set(mine))
        ranked = by_bound[indptr[p]:indptr[p + 1]]
        assert sorted(ranked.tolist()) == list(range(indptr[p], indptr[p + 1]))
        assert np.all(np.diff(b[ranked]) >= 0)
        assert b[indptr[p]:indptr[p + 1]].tolist() == pytest.approx(every[p, mine].tolist())
        if extra[p] >= 0:
            assert extra[p] in mine
        nearest = [q for q in mine if q != extra[p]] if len(mine) > k else mine
        assert len(nearest) == k
        rest = [q for q in range(len(targets)) if q not in nearest]
        assert all(every[p, q] >= every[p, nearest].max() - 1e-9 for q in rest)


def test_nearest_pairs_of_a_bad_count_is_a_typed_error() -> None:
    cells = np.array([[0, 0]])
    for bad in (0, -1, 1.5, True):
        with pytest.raises(OptionError, match="best"):
            fields.nearest_pairs(cells, cells, bad, at_sources=np.zeros((1, 0)),
                                 at_targets=np.zeros((1, 0)))


@given(st.lists(st.sampled_from([0.0, 3.0, 1e3, 2.0**31 - 1, 2.0**31, -5.0, -2.0**31,
                                 math.inf, -math.inf, math.nan]), max_size=6),
       st.lists(st.sampled_from([0.0, 7.0, 2.0**31, math.inf, math.nan]), max_size=6),
       st.booleans())
@example([-math.inf, 3.0], [7.0], False)
@example([-2.0**31], [], False)
@example([3.0], [math.nan], False)
def test_landmark_fields_are_compared_as_int32_only_where_that_is_exact(
        at_s: list[float], at_t: list[float], diagonal: bool) -> None:
    """int32 exactly when 4-connected, some fields given, every value finite and within
    int32 (independent reference: every element looked at)."""
    a, b = np.array(at_s).reshape(-1, 1), np.array(at_t).reshape(-1, 1)
    every = np.concatenate([a.ravel(), b.ravel()])
    exact = (not diagonal and every.size > 0 and bool(np.isfinite(every).all())
             and all(abs(x) < 2**31 for x in every))
    assert fields._landmark_kind(a, b, diagonal) is (np.int32 if exact else np.float64)
