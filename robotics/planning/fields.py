"""Distance fields: exact path costs from one cell to every cell, batches of them, and the
lower bounds that estimate a cost without a search of its own.

The fastest exact method per move model (`robotics.planning.field_kernels`): breadth-first
search on 4-connected grids, a two-queue Dijkstra (no heap) on octile grids. Both give the
same float64 costs as the heap Dijkstra they replace. `field_matrix` runs one search per
source in a single compiled call, each stopped once every target is settled, with each
worker's workspace reused and the sources split over ``workers`` threads.

`sparse_costs` runs small searches that report only the pairs they settle (no matrix), and
`pairs_below` finds, without searching, the pairs whose lower bound (Manhattan / octile
distance, raised by landmark (ALT) bounds from exact fields already computed) is below a
limit, and `nearest_pairs` each source's nearest targets by that bound: what the lazy
assignment (`robotics.fleets.assign.assign_tasks`) is built from.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba
import numpy as np

from robotics.errors import OptionError
from robotics.planning import field_kernels as k
from robotics.planning.grid import Cell, GridMap

#: below this many cells to search (sources x padded cells) `field_matrix` runs on one thread:
#: a parallel region costs tens of microseconds to start on a quiet machine and milliseconds on
#: a busy one, while a small map's whole matrix takes microseconds (the paper's warehouse with
#: six robots: ~2 µs serial against 1-4 ms through two threads, measured under load)
PARALLEL_MIN_CELLS = 1_000_000
#: side of the squares `pairs_below` buckets its targets in (cells)
BUCKET = 16
#: landmarks whose exact fields `map_landmarks` keeps with a map
MAP_LANDMARKS = 64


def default_workers() -> int:
    """Threads `field_matrix` uses unless told otherwise: numba's thread count."""
    return int(numba.get_num_threads())


def distance_field(grid: GridMap, source: Cell, *, diagonal: bool = False) -> np.ndarray:
    """Exact path costs from ``source`` to every cell (rows x cols; inf where unreachable).

    Moves are symmetric, so it is also the cost from every cell *to* ``source``. Raises
    `InvalidCellError` for a source off the map or blocked.
    """
    out = padded_field(grid, grid.index_of(source, "source"), diagonal=diagonal)
    return np.ascontiguousarray(out.reshape(grid.rows + 2, grid.cols + 2)[1:-1, 1:-1])


def padded_field(grid: GridMap, source: int, *, diagonal: bool = False) -> np.ndarray:
    """`distance_field` from padded index ``source`` over `GridMap.padded_free`'s layout (flat;
    inf on blocked cells, the border and where unreachable): what compiled searches use."""
    return k.field(grid.padded_free, grid.padded_width, source, bool(diagonal))


class LazyFields:
    """Exact distance fields from a few padded ``sources``, each searched only as far as the
    cells asked for need (a resumable search, after Silver's reverse-resumable A*): a space-time
    search that looks at a few hundred cells pays for those, not for the whole map. The
    distances are those of `padded_field`, bit for bit. ``record`` is what compiled code
    passes to `robotics.planning.field_kernels.lazy_distance`.

    Use it as a context manager: on exit its workspace is reset (only the cells the searches
    touched) and kept for the next one on this grid and thread.
    """

    def __init__(self, grid: GridMap, sources: np.ndarray, *, diagonal: bool = False) -> None:
        self.grid, self.diagonal = grid, bool(diagonal)
        sources = np.asarray(sources, dtype=np.int64)
        pool: dict[tuple[bool, int], list[tuple[np.ndarray, ...]]] = _scratch(grid, "lazy", dict)
        free = pool.setdefault((self.diagonal, sources.size), [])
        self.record = free.pop() if free else k.lazy_fields(grid.padded_free, sources.size,
                                                            self.diagonal)
        k.lazy_start(self.record, sources, self.diagonal)
        self._pool = free

    def __enter__(self) -> LazyFields:
        return self

    def __exit__(self, *exc: object) -> None:
        k.lazy_reset(self.grid.padded_free, self.record)
        self._pool.append(self.record)

    def distance(self, source: int, index: int) -> float:
        """The distance from ``sources[source]`` to padded index ``index``."""
        return float(k.lazy_distance(self.grid.padded_free, self.grid.padded_width,
                                     self.diagonal, self.record, source, index))


def field_matrix(grid: GridMap, sources: np.ndarray, targets: np.ndarray, *,
                 diagonal: bool = False, workers: int | None = None) -> np.ndarray:
    """Exact costs ``out[i, j]`` from ``sources[j]`` to ``targets[i]`` (padded indices of free
    cells, see `GridMap.index_of`); inf where unreachable. One search per source, each
    stopped once every target is settled."""
    workers = default_workers() if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise OptionError(f"workers {workers!r} is not allowed; allowed: an integer >= 1")
    sources = np.ascontiguousarray(sources, dtype=np.int64)
    targets = np.ascontiguousarray(targets, dtype=np.int64)
    out, bounds = np.empty((targets.size, sources.size)), np.empty(sources.size)
    if sources.size == 0 or targets.size == 0:
        return out
    mark = np.zeros(grid.padded_free.size, dtype=np.uint8)
    mark[targets] = 1
    want = int(np.count_nonzero(mark))
    workers = min(workers, sources.size)
    if workers == 1 or sources.size * grid.padded_free.size < PARALLEL_MIN_CELLS:
        k.field_columns(grid.padded_free, grid.padded_width, sources, 0, 1, targets, mark, want,
                        bool(diagonal), out, bounds)
    else:
        k.field_matrix(grid.padded_free, grid.padded_width, sources, targets, mark, want,
                       bool(diagonal), workers, out, bounds)
    return out


def sparse_costs(grid: GridMap, sources: np.ndarray, targets: np.ndarray, *,
                 counts: np.ndarray | None = None, listed: list[np.ndarray] | None = None,
                 diagonal: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact costs of the pairs that small searches settle, as a sparse list, never a matrix.

    The search from ``sources[k]`` (padded indices, like ``targets``) stops once
    ``counts[k]`` distinct target cells are settled or, with ``listed``, once the targets
    ``listed[k]`` (indices into ``targets``) all are. Returns ``(source, target, cost,
    bounds)``: every settled pair (indices into ``sources`` and ``targets``; each once per
    search) with its exact cost, and ``bounds[k]`` a lower bound on the cost from
    ``sources[k]`` to every target its search did not settle (inf when it covered the
    whole component). Work grows with the cells searched, not with sources x targets.
    """
    sources = np.ascontiguousarray(sources, dtype=np.int64)
    targets = np.ascontiguousarray(targets, dtype=np.int64)
    first = np.full(grid.padded_free.size, -1, dtype=np.int64)
    nxt = np.full(targets.size, -1, dtype=np.int64)
    for t in range(targets.size - 1, -1, -1):  # chains in target order (duplicates allowed)
        nxt[t], first[targets[t]] = first[targets[t]], t
    mark = (first >= 0).astype(np.uint8)
    if listed is None:
        if counts is None:
            raise OptionError("sparse_costs needs counts or listed targets; allowed: one of them")
        counts = np.ascontiguousarray(np.broadcast_to(counts, sources.shape), dtype=np.int64)
        ptr, cells = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    else:
        counts = np.zeros(sources.size, dtype=np.int64)
        ptr = np.concatenate([[0], np.cumsum([len(x) for x in listed])]).astype(np.int64)
        cells = (targets[np.concatenate(listed).astype(np.int64)] if len(listed)
                 else np.zeros(0, dtype=np.int64))
    out_s, out_t, out_c, used, bounds = k.sparse_columns(
        grid.padded_free, grid.padded_width, sources, mark, counts, ptr, cells, first, nxt,
        bool(diagonal))
    return out_s[:used], out_t[:used], out_c[:used], bounds


def pairs_below(sources: np.ndarray, targets: np.ndarray, limit_sources: np.ndarray,
                limit_targets: np.ndarray, *, floor_sources: np.ndarray,
                floor_targets: np.ndarray, at_sources: np.ndarray, at_targets: np.ndarray,
                diagonal: bool = False,
                tol: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pairs (i, j) of cells ``sources[i]``, ``targets[j]`` ((n, 2) rows and columns, all
    in one component) whose lower bound on the path cost is below ``limit_sources[i] +
    limit_targets[j] - tol``, and those bounds. The bound is the largest of
    ``floor_sources[i]``, ``floor_targets[j]``, the Manhattan (octile) distance and the
    landmark (ALT) bounds of the landmarks whose exact fields at the cells are
    ``at_sources`` / ``at_targets`` (cells x landmarks). A source looks only at the targets
    near enough (bucketed in squares of `BUCKET` cells), so small limits cost little."""
    i, j, bound, _ = _below(sources, targets, limit_sources, limit_targets, floor_sources,
                            floor_targets, at_sources, at_targets, diagonal, tol, 0, None)
    return i, j, bound


def best_pairs_below(sources: np.ndarray, targets: np.ndarray, limit_sources: np.ndarray,
                     limit_targets: np.ndarray, *, best: int, floor_sources: np.ndarray,
                     floor_targets: np.ndarray, at_sources: np.ndarray, at_targets: np.ndarray,
                     leave_out: tuple[np.ndarray, np.ndarray] | None = None,
                     diagonal: bool = False, tol: float = 0.0,
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Of `pairs_below`'s pairs, each source's ``best`` (>= 1) most below its limits (least
    ``bound - limit_sources[i] - limit_targets[j]``; ties in `pairs_below`'s order), sorted
    by source and then by that: what partial pricing of an assignment takes, found without
    listing (or bounding with every landmark) the pairs that cannot be among them.
    ``leave_out`` (``ptr``, ``targets``; CSR) names the targets of each source to pass over
    (pairs already known). Returns ``(i, j, bound, more)``; ``more[i]``: source i had more
    pairs below than it got."""
    if isinstance(best, bool) or not isinstance(best, int) or best < 1:
        raise OptionError(f"best {best!r} pairs per source is not allowed; allowed: an "
                          "integer >= 1")
    return _below(sources, targets, limit_sources, limit_targets, floor_sources, floor_targets,
                  at_sources, at_targets, diagonal, tol, best, leave_out)


def _below(sources: np.ndarray, targets: np.ndarray, limit_sources: np.ndarray,
           limit_targets: np.ndarray, floor_sources: np.ndarray, floor_targets: np.ndarray,
           at_sources: np.ndarray, at_targets: np.ndarray, diagonal: bool, tol: float,
           best: int, leave_out: tuple[np.ndarray, np.ndarray] | None,
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`pairs_below` / `best_pairs_below` (``best`` 0: all pairs): the targets bucketed for
    `robotics.planning.field_kernels.below`."""
    def f64(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a, dtype=np.float64)

    def i64(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a, dtype=np.int64)

    src = i64(sources).reshape(-1, 2)
    tgt = i64(targets).reshape(-1, 2)
    extent = np.concatenate([src, tgt]).max(axis=0) + 1 if len(src) and len(tgt) else (1, 1)
    rows, buckets = (int(x) // BUCKET + 1 for x in extent)
    square = (tgt[:, 0] // BUCKET) * buckets + tgt[:, 1] // BUCKET
    order = np.argsort(square, kind="stable")
    ptr = np.searchsorted(square[order], np.arange(rows * buckets + 1))
    skip_ptr, skip = ((i64(leave_out[0]), i64(leave_out[1])) if leave_out is not None else
                      (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)))
    out_i, out_j, out_b, used, more = k.below(
        src, tgt, f64(floor_sources), f64(floor_targets), f64(at_sources), f64(at_targets),
        f64(limit_sources), f64(limit_targets), float(tol), bool(diagonal), order, ptr,
        buckets, BUCKET, int(best), skip_ptr, skip)
    return out_i[:used], out_j[:used], out_b[:used], more


def nearest_pairs(sources: np.ndarray, targets: np.ndarray, best: int, *,
                  at_sources: np.ndarray, at_targets: np.ndarray,
                  extra: np.ndarray | None = None,
                  diagonal: bool = False,
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each source's ``best`` nearest targets by lower bound (`pair_bounds`' bound; ties in
    scan order), found without bounding every pair, plus target ``extra[i]`` of source i
    where given (-1: none): CSR ``(indptr, targets, bounds, by_bound)``, each source's
    targets sorted, and ``by_bound`` its pairs' indices by bound, least first (what an
    auction's bids stop early on; cells (n, 2), landmark fields at them as for
    `pair_bounds`)."""
    if isinstance(best, bool) or not isinstance(best, int) or best < 1:
        raise OptionError(f"best {best!r} nearest targets per source is not allowed; "
                          "allowed: an integer >= 1")
    src = np.ascontiguousarray(sources, dtype=np.int64).reshape(-1, 2)
    tgt = np.ascontiguousarray(targets, dtype=np.int64).reshape(-1, 2)
    extra = (np.full(len(src), -1, dtype=np.int64) if extra is None
             else np.ascontiguousarray(extra, dtype=np.int64))
    extent = np.concatenate([src, tgt]).max(axis=0) + 1 if len(src) and len(tgt) else (1, 1)
    # squares of about two targets each: few squares to scan, few targets per square
    size = max(4, int(np.sqrt(2.0 * extent[0] * extent[1] / max(len(tgt), 1))))
    rows, buckets = (int(x) // size + 1 for x in extent)
    square = (tgt[:, 0] // size) * buckets + tgt[:, 1] // size
    order = np.argsort(square, kind="stable")
    ptr = np.searchsorted(square[order], np.arange(rows * buckets + 1))
    kind = _landmark_kind(at_sources, at_targets, diagonal)
    result: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] = k.nearest(
        src, tgt, np.ascontiguousarray(at_sources, dtype=kind),
        np.ascontiguousarray(at_targets, dtype=kind), min(best, len(tgt)), extra,
        bool(diagonal), order, ptr, buckets, size)
    return result


def pair_bounds(sources: np.ndarray, targets: np.ndarray, i: np.ndarray, j: np.ndarray, *,
                at_sources: np.ndarray, at_targets: np.ndarray,
                diagonal: bool = False) -> np.ndarray:
    """The lower bound on the path cost of each pair (``sources[i[q]]``, ``targets[j[q]]``):
    the largest of the Manhattan (octile) distance and the landmark (ALT) bounds, the same
    bound `pairs_below` prices with (``at_sources`` / ``at_targets``: the landmarks' exact
    fields at the cells, cells x landmarks)."""
    return k.pair_bounds(np.ascontiguousarray(sources, dtype=np.int64).reshape(-1, 2),
                         np.ascontiguousarray(targets, dtype=np.int64).reshape(-1, 2),
                         np.ascontiguousarray(i, dtype=np.int64),
                         np.ascontiguousarray(j, dtype=np.int64),
                         np.ascontiguousarray(at_sources, dtype=np.float64),
                         np.ascontiguousarray(at_targets, dtype=np.float64), bool(diagonal))


def bound_matrix(sources: np.ndarray, targets: np.ndarray, *, at_sources: np.ndarray,
                 at_targets: np.ndarray, diagonal: bool = False) -> np.ndarray:
    """`pair_bounds` of every pair, sources x targets: the dense lower-bound matrix, for
    problems small enough to solve whole. On 4-connected grids the landmark fields (integer
    costs) are compared as integers, several times faster; the bounds are the same."""
    src = np.ascontiguousarray(sources, dtype=np.int64).reshape(-1, 2)
    tgt = np.ascontiguousarray(targets, dtype=np.int64).reshape(-1, 2)
    at_s, at_t = np.asarray(at_sources), np.asarray(at_targets)
    kind = _landmark_kind(at_s, at_t, diagonal)
    out: np.ndarray = k.bound_matrix(src, tgt, np.ascontiguousarray(at_s, dtype=kind),
                                     np.ascontiguousarray(at_t, dtype=kind), bool(diagonal))
    return out


def _landmark_kind(at_s: np.ndarray, at_t: np.ndarray, diagonal: bool) -> type:
    """The type the kernels compare landmark fields in: int32 where the fields are integer
    costs (4-connected, all finite: exact as integers, and the comparisons run on SIMD
    lanes, several times faster), else float64."""
    at_s, at_t = np.asarray(at_s), np.asarray(at_t)
    if diagonal or at_s.size + at_t.size == 0:
        return np.float64
    # the extremes alone, no temporary arrays (an inf or a nan anywhere fails the comparison)
    ends = [x for a in (at_s, at_t) for x in (a.min(initial=0), a.max(initial=0))]
    exact_ints = bool(np.abs(ends).max() < 2**31)
    return np.int32 if exact_ints else np.float64


def map_landmarks(grid: GridMap, *, diagonal: bool = False) -> np.ndarray:
    """Exact fields of `MAP_LANDMARKS` landmarks (free cells drawn with a fixed seed) at every
    padded cell, padded cells x landmarks (inf where a landmark cannot reach): searched once
    per map and move model and kept with the map (like `component_labels`), so that every set
    of robots and tasks on it gets landmark (ALT) bounds without a search of its own.
    float32 on 4-connected grids (integer costs: exact), float64 on octile ones."""
    def make() -> np.ndarray:
        free = np.flatnonzero(grid.padded_free)
        chosen = np.random.default_rng(0).choice(free.size, min(MAP_LANDMARKS, free.size),
                                                 replace=False)
        fields = np.full((grid.padded_free.size, chosen.size), np.inf,
                         dtype=np.float64 if diagonal else np.float32)
        fields[free] = field_matrix(grid, free[np.sort(chosen)], free, diagonal=diagonal)
        return fields

    fields: np.ndarray = _scratch(grid, f"landmarks_{'octile' if diagonal else 'grid'}", make)
    return fields


def component_labels(grid: GridMap) -> np.ndarray:
    """The 4-connected component label of every cell (0 on blocked cells), cached per map."""
    def label() -> np.ndarray:
        from scipy import ndimage  # only the lower bounds need it, not the fields

        return ndimage.label(~grid.blocked)[0]

    labels: np.ndarray = _scratch(grid, "components", label)
    return labels


def _scratch(grid: GridMap, name: str, make: Callable[[], Any]) -> Any:
    """The grid's per-thread scratch object ``name``, made by ``make()`` on first use."""
    found = getattr(grid._local, name, None)
    if found is None:
        found = make()
        setattr(grid._local, name, found)
    return found
