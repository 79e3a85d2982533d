"""Distance fields: exact path costs from one cell to every cell, batches of them, and the
lower bounds that estimate a cost without a search of its own.

The fastest exact method per move model (`robotics.planning.field_kernels`): breadth-first
search on 4-connected grids, a two-queue Dijkstra (no heap) on octile grids. Both give the
same float64 costs as the heap Dijkstra they replace. `field_matrix` runs one search per
source in a single compiled call, each stopped once every target is settled, with each
worker's workspace reused and the sources split over ``workers`` threads.

`lower_bounds` estimates costs without searching: the Manhattan / octile distance (inf
between components), raised by landmark (ALT) bounds from exact fields already computed.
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
    cells, see `GridMap.index_of`); inf where unreachable."""
    return _searches(grid, sources, targets, None, diagonal, workers)[0]


def nearest_costs(grid: GridMap, sources: np.ndarray, targets: np.ndarray, count: int, *,
                  diagonal: bool = False,
                  workers: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """`field_matrix` for each source's ``count`` nearest targets only: each search stops once
    ``count`` targets are settled, so it covers a small neighbourhood, not the map.

    Returns ``(out, bounds)``: ``out[i, j]`` the exact cost from ``sources[j]`` to
    ``targets[i]`` where that search settled it (at least the ``count`` nearest), inf elsewhere;
    ``bounds[j]`` a lower bound on the cost from ``sources[j]`` to every target it did not
    settle (inf when its search covered the whole component).
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise OptionError(f"count {count!r} of nearest targets is not allowed; allowed: an "
                          "integer >= 1")
    return _searches(grid, sources, targets, count, diagonal, workers)


def _searches(grid: GridMap, sources: np.ndarray, targets: np.ndarray, count: int | None,
              diagonal: bool, workers: int | None) -> tuple[np.ndarray, np.ndarray]:
    """One compiled search per source, stopped once ``count`` (None: all) distinct targets are
    settled: the costs and the bounds of `nearest_costs`."""
    workers = default_workers() if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise OptionError(f"workers {workers!r} is not allowed; allowed: an integer >= 1")
    sources = np.ascontiguousarray(sources, dtype=np.int64)
    targets = np.ascontiguousarray(targets, dtype=np.int64)
    out, bounds = np.empty((targets.size, sources.size)), np.empty(sources.size)
    if sources.size == 0 or targets.size == 0:
        return out, bounds
    mark = np.zeros(grid.padded_free.size, dtype=np.uint8)
    mark[targets] = 1
    distinct = int(np.count_nonzero(mark))
    want = distinct if count is None else min(count, distinct)
    workers = min(workers, sources.size)
    if workers == 1 or sources.size * grid.padded_free.size < PARALLEL_MIN_CELLS:
        k.field_columns(grid.padded_free, grid.padded_width, sources, 0, 1, targets, mark, want,
                        bool(diagonal), out, bounds)
    else:
        k.field_matrix(grid.padded_free, grid.padded_width, sources, targets, mark, want,
                       bool(diagonal), workers, out, bounds)
    return out, bounds

def lower_bounds(grid: GridMap, sources: np.ndarray, targets: np.ndarray, *,
                 diagonal: bool = False, at_sources: np.ndarray | None = None,
                 at_targets: np.ndarray | None = None,
                 nearest: np.ndarray | None = None) -> np.ndarray:
    """Lower bounds ``out[i, j]`` on the cost from cell ``sources[i]`` to cell ``targets[j]``
    ((n, 2) row and column arrays), with no search of their own.

    inf where the cells lie in different components (exact: a diagonal move needs both
    orthogonal cells free, so octile and 4-connected components are the same), else the
    Manhattan (octile with ``diagonal``) distance, raised by the landmark (ALT) bounds
    ``|d(L, s) - d(L, t)|`` of the landmarks ``nearest[j]`` when given: ``at_sources``
    (sources x landmarks) and ``at_targets`` (targets x landmarks) hold the landmarks' exact
    fields at those cells.
    """
    labels = _components(grid)
    s = np.ascontiguousarray(np.asarray(sources, dtype=np.int64).reshape(-1, 2))
    t = np.ascontiguousarray(np.asarray(targets, dtype=np.int64).reshape(-1, 2))
    if nearest is None or at_sources is None or at_targets is None:
        at_sources, at_targets = np.zeros((len(s), 0)), np.zeros((len(t), 0))
        nearest = np.zeros((len(t), 0), dtype=np.int64)
    out = np.empty((len(s), len(t)))
    k.lower_bounds(s, t, labels[s[:, 0], s[:, 1]], labels[t[:, 0], t[:, 1]],
                   np.ascontiguousarray(at_sources, dtype=np.float64),
                   np.ascontiguousarray(at_targets, dtype=np.float64),
                   np.ascontiguousarray(nearest, dtype=np.int64), bool(diagonal), out)
    return out


def _components(grid: GridMap) -> np.ndarray:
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
