"""A* on grid maps: a tuned heap planner and the textbook open-list-scan planner.

Both run as compiled kernels (`robotics.planning.astar_kernels`) and share one interface, one validation
and one set of approximation sites:

- ``robotics.astar.astar:neighbours`` (loop): the loop over a cell's allowed moves;
- ``robotics.astar.astar:open_scan`` (loop): the textbook planner's scan for the open
  minimum (the tuned planner has no such loop);
- ``robotics.astar.astar:weight`` (param): the heuristic weight w >= 1 (weighted A*,
  cost <= w * optimal);
- ``robotics.astar.astar:endorse``: an approximate path that leaves the map, crosses a
  blocked cell, jumps or misses start or goal is replaced by an exact re-run.

Moves: 4-connected (N, E, S, W) by default; ``diagonal=True`` adds NE, SE, SW, NW at cost
sqrt(2), only when both orthogonal cells beside the move are free (no corner cutting).
Heuristics: Manhattan (4-connected), octile (8-connected); both consistent, so exact A* is
optimal without re-expanding nodes.

Tie-breaking (deterministic): the tuned planner pops the smallest f, then the larger g
(deeper nodes first: on open floors it expands little more than the path), remaining ties in
heap order; the textbook planner keeps the first open-list entry (insertion order) with the
smallest f. `astar_batch`'s ``ties="last"`` (what the task pipeline plans with) breaks the
remaining ties of an exact 4-connected search towards the entry pushed last instead: a bucket
queue (`astar_kernels.astar_bucket`), about twice as fast, paths as short, some of them other.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

import approxkit as ak
from robotics.errors import NoPathError, OptionError
from robotics.planning import astar_kernels as k
from robotics.planning.grid import Cell, GridMap

VARIANTS = ("tuned", "textbook")
NEIGHBOURS = "robotics.astar.astar:neighbours"
OPEN_SCAN = "robotics.astar.astar:open_scan"
WEIGHT = "robotics.astar.astar:weight"
NAMESPACE = "robotics.astar"  # the site ids' prefix, kept from where the planner used to live
PAPER_RATES = (0.2, 0.25, 0.33, 0.5, 0.6, 0.75, 0.8, 0.83, 0.85, 0.88)  # the paper's Table 1
LOOP_LEVELS = tuple(ak.Modulo(r) for r in PAPER_RATES)
EXACT = ak.Exact()
_MAX_GEN = 2**31 - 2

ak.declare(NEIGHBOURS, "loop", LOOP_LEVELS)
ak.declare(OPEN_SCAN, "loop", LOOP_LEVELS)


class Path:
    """A planned path: its cells from start to goal, its cost and the nodes expanded.

    ``array`` holds the cells as an (n, 2) int array of (row, col); ``cells`` is the same as
    a list of tuples, built on first access (planners that only need the cost or the array
    never pay for it).
    """

    __slots__ = ("_cells", "array", "cost", "expansions")

    def __init__(self, cells: list[Cell] | np.ndarray, cost: float, expansions: int) -> None:
        if isinstance(cells, np.ndarray):
            self.array = cells.astype(np.int64, copy=False).reshape(-1, 2)
            self._cells: list[Cell] | None = None
        else:
            self._cells = [(int(r), int(c)) for r, c in cells]
            self.array = np.array(self._cells, dtype=np.int64).reshape(-1, 2)
        self.cost = float(cost)
        self.expansions = int(expansions)

    @classmethod
    def _of(cls, array: np.ndarray, cost: float, expansions: int) -> Path:
        """A path straight from a kernel's (n, 2) int64 array (no conversions)."""
        path = object.__new__(cls)
        path.array, path._cells, path.cost, path.expansions = array, None, cost, expansions
        return path

    @property
    def cells(self) -> list[Cell]:
        if self._cells is None:
            self._cells = list(zip(self.array[:, 0].tolist(), self.array[:, 1].tolist(),
                                   strict=True))
        return self._cells

    @property
    def moves(self) -> int:
        """Number of moves (``len(cells) - 1``)."""
        return len(self.array) - 1

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Path) and self.cost == other.cost
                and self.expansions == other.expansions
                and np.array_equal(self.array, other.array))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Path(cells={self.cells!r}, cost={self.cost!r}, expansions={self.expansions!r})"


@dataclass(slots=True)
class SearchResult:
    """What one kernel run produced: the path (None when none was found) and loop counts."""

    path: Path | None
    expansions: int
    counts: dict[str, tuple[int, ...]]  # site id -> (executed, skipped, loop entries)


class _Workspace:
    """Per-grid, per-thread scratch arrays (layout in `robotics.planning.astar_kernels`), valid for one
    query where ``seen == gen`` (`astar_kernels.astar_grid`'s words: unseen between queries, each
    search sets back the cells it saw)."""

    def __init__(self, free: np.ndarray) -> None:
        self.cells = free.size
        self.blank = np.where(free, 0, -1).astype(np.int32)  # `astar_grid`: blocked cells < 0
        self.heads: np.ndarray | None = None
        self.gen = 0
        self.grow(self.cells)

    def grow(self, capacity: int) -> None:
        """(Re)allocate for a heap of ``capacity`` entries (at least one per cell)."""
        size = max(capacity, self.cells)
        self.ints = np.zeros((6, size), dtype=np.int64)
        self.floats = np.empty((3, size), dtype=np.float64)
        self.words = self.blank.copy()  # `astar_grid`'s cells
        self.keys = np.empty(size, dtype=np.int64)  # `astar_grid`'s heap keys
        self.heap_capacity = size
        self.gen = 0

    def bucket_heads(self) -> np.ndarray:
        """`astar_kernels.astar_bucket`'s lists per (g, level), all -1 (made on first use)."""
        if self.heads is None:
            self.heads = np.full(2 * self.cells + 6, -1, dtype=np.int64)
        return self.heads

    def integer(self, diagonal: bool) -> bool:
        """Whether exact tuned searches here run on `astar_kernels.astar_grid` (4-connected,
        and every g fits its bits)."""
        return not diagonal and self.cells <= k.G_MASK

    def restart(self) -> None:
        """Clear every query's marks and count generations from 0 again."""
        self.ints[0] = 0
        self.words[:] = self.blank
        self.gen = 0

    def next_gen(self) -> int:
        if self.gen >= _MAX_GEN:
            self.restart()
        self.gen += 1
        return self.gen


def workspace(grid: GridMap) -> _Workspace:
    """The calling thread's scratch space for ``grid`` (created on first use)."""
    ws: _Workspace | None = getattr(grid._local, "astar", None)
    if ws is None:
        ws = _Workspace(grid.padded_free)
        grid._local.astar = ws
    return ws


@lru_cache(maxsize=256)
def encode_knob(knob: ak.Knob, site: str) -> k.KnobRecord:
    """A loop knob as the kernels' record ``(mode, p, q, rate, base=0)``; other knobs are
    refused."""
    if knob.is_exact:
        return k.EXACT_KNOB
    if isinstance(knob, ak.RateKnob):
        p, q = knob.fraction.numerator, knob.fraction.denominator
        if isinstance(knob, ak.Modulo):
            mode = k.MODULO_GLOBAL if knob.scope == "global" else k.MODULO_LOOP
        elif isinstance(knob, ak.Truncate):
            mode = k.TRUNCATE_END if knob.keep == "end" else k.TRUNCATE_START
        else:
            mode = k.RANDOM
        return (mode, p, q, knob.rate, 0)
    raise OptionError(
        f"knob {knob} cannot drive the loop site {site}; allowed: exact, modulo, truncate, random"
    )


_STATEFUL = frozenset({k.MODULO_GLOBAL, k.RANDOM})


def _so_far(site: str) -> tuple[int, int]:
    """(iterations, loop entries) the active run has recorded for a native site so far."""
    c = ak.counted(site)
    return (c.executed + c.skipped, c.entries)


def _call_seed(knobs: tuple[ak.Knob, ...], entries: tuple[int, ...]) -> int:
    """The per-call seed of the kernel's random stream: reproducible from the knobs' seeds and
    how far the run has got, so consecutive calls in one run draw different streams."""
    seeds = tuple(kn.seed if isinstance(kn, ak.Random) else -1 for kn in knobs)
    return zlib.crc32(repr((seeds, entries)).encode())


def search(
    grid: GridMap,
    start: Cell,
    goal: Cell,
    *,
    diagonal: bool = False,
    variant: str = "tuned",
    weight: float = 1.0,
    neighbours: ak.Knob = EXACT,
    open_scan: ak.Knob = EXACT,
) -> SearchResult:
    """Run one planner kernel with the given loop knobs; validates cells and options.

    A ``global`` Modulo count continues from what the active run (if any) has recorded for
    the site, like approxkit's own loops; the counts are recorded into that run.
    """
    path, expansions, c = _plan(grid, start, goal, diagonal, variant, weight, neighbours,
                                open_scan)
    counts = {NEIGHBOURS: c[0:3]}
    if variant == "textbook":
        counts[OPEN_SCAN] = c[3:6]
    return SearchResult(path, expansions, counts)


def _plan(grid: GridMap, start: Cell, goal: Cell, diagonal: bool, variant: str, weight: float,
          neighbours: ak.Knob, open_scan: ak.Knob) -> tuple[Path | None, int, tuple[int, ...]]:
    """`search` without the result object: (path or None, expansions, (neighbour executed,
    skipped, entries, scan executed, skipped, entries))."""
    s = grid.index_of(start, "start")
    t = grid.index_of(goal, "goal")
    if diagonal is not False and diagonal is not True and type(diagonal) is not np.bool_:
        raise OptionError(f"diagonal {diagonal!r} is not allowed; allowed: True or False")
    if variant != "tuned" and variant != "textbook":  # noqa: PLR1714 - the fast test first
        raise OptionError(f"variant {variant!r} is unknown; allowed: {', '.join(VARIANTS)}")
    if weight != 1.0 and (isinstance(weight, bool) or not (
            isinstance(weight, int | float) and math.isfinite(weight) and weight >= 1)):
        raise OptionError(f"heuristic weight {weight!r} is not allowed; allowed: a number >= 1")
    tuned = variant == "tuned"
    nb = k.EXACT_KNOB if neighbours is EXACT else encode_knob(neighbours, NEIGHBOURS)
    sc = k.EXACT_KNOB if tuned or open_scan is EXACT else encode_knob(open_scan, OPEN_SCAN)
    seed = 0
    approximate = nb[0] != k.EXACT or sc[0] != k.EXACT
    if approximate and _STATEFUL.intersection((nb[0], sc[0])):
        # global counts and random streams continue from where the run has got
        nb_base, nb_entries = _so_far(NEIGHBOURS)
        sc_base, sc_entries = _so_far(OPEN_SCAN)
        nb, sc = (*nb[:4], nb_base), (*sc[:4], sc_base)
        if k.RANDOM in (nb[0], sc[0]):
            seed = _call_seed((neighbours, open_scan), (nb_entries, sc_entries))
    ws = workspace(grid)
    integer = tuned and weight == 1.0 and not approximate and ws.integer(diagonal)
    kernel = k.astar_heap if tuned else k.astar_scan
    while True:
        if integer:  # the same search on one word per cell (`astar_kernels.astar_grid`)
            n, expansions, ne = k.astar_grid(
                ws.words, ws.keys[:0], ws.keys, ws.ints[3], ws.ints[2], ws.heap_capacity,
                grid.padded_width, s, t, ws.ints[4], ws.ints[5])
            ns = se = ss = scans = 0
        else:
            n, expansions, ne, ns, se, ss, scans = kernel(
                grid.padded_free, ws.ints, ws.floats, ws.heap_capacity, grid.padded_width, s,
                t, diagonal, float(weight), nb, sc, seed, ws.next_gen(),
            )
        if n >= 0:
            break
        ws.grow(2 * ws.heap_capacity)  # the lazy-deletion heap overflowed: grow it, search again
    counts = (ne, ns, expansions - (1 if n else 0), se, ss, scans)
    if approximate or ak.current_run() is not None:
        ak.record(NEIGHBOURS, executed=ne, skipped=ns, entries=counts[2])
        if not tuned:
            ak.record(OPEN_SCAN, executed=se, skipped=ss, entries=scans)
    if not n:
        return None, expansions, counts
    cost = float(n - 1) if integer else ws.floats.item(0, t)
    return Path._of(ws.ints[4:6, :n].T.copy(), cost, expansions), expansions, counts


@dataclass(frozen=True, slots=True)
class PathBatch:
    """Paths of many queries, one after another: query q's cells are
    ``cells[offsets[q]:offsets[q + 1]]`` (none when ``found[q]`` is False), its expansions
    ``expansions[q]``."""

    cells: np.ndarray
    offsets: np.ndarray
    expansions: np.ndarray
    found: np.ndarray

    @classmethod
    def gathered(cls, cells: np.ndarray, first: np.ndarray, lengths: np.ndarray,
                 expansions: np.ndarray) -> PathBatch:
        """The batch whose query q has the path ``cells[first[q]:first[q] + lengths[q]]``
        (none where ``lengths[q]`` is 0) and ``expansions[q]``: paths found in another order
        or by other calls, put in query order in one copy."""
        offsets = np.concatenate([[0], np.cumsum(lengths)])
        return cls(k.gathered_cells(cells, first, lengths, offsets), offsets, expansions,
                   lengths > 0)

    @classmethod
    def combined(cls, n: int,
                 parts: Sequence[tuple[PathBatch, np.ndarray, np.ndarray]]) -> PathBatch:
        """The batch of ``n`` queries where, for each part ``(batch, picked, queries)``,
        query ``queries[i]`` has ``batch``'s path ``picked[i]``; a query in no part has none."""
        lengths, first, expansions = (np.zeros(n, dtype=np.int64) for _ in range(3))
        cells = [np.zeros((0, 2), dtype=np.int64)]
        base = 0
        for batch, picked, queries in parts:
            lengths[queries] = np.diff(batch.offsets)[picked]
            first[queries] = batch.offsets[picked] + base
            expansions[queries] = batch.expansions[picked]
            cells.append(batch.cells)
            base += len(batch.cells)
        return cls.gathered(np.concatenate(cells), first, lengths, expansions)

    def costs(self) -> np.ndarray:
        """Each query's path cost from its cells: 1 a straight move, sqrt(2) a diagonal one
        (0 where ``found`` is False)."""
        into = np.zeros(len(self.cells), dtype=np.int64)  # 1 where a diagonal move enters a cell
        into[1:] = np.abs(np.diff(self.cells, axis=0)).sum(axis=1) == 2
        firsts = self.offsets[:-1]
        into[firsts[firsts < len(self.cells)]] = 0  # a path's first cell: no move enters it
        before = np.concatenate([[0], np.cumsum(into)])
        slanted = before[self.offsets[1:]] - before[firsts]
        moves = np.maximum(np.diff(self.offsets) - 1, 0)
        return np.where(self.found, moves - slanted + math.sqrt(2) * slanted, 0.0)


def planner_is_exact() -> bool:
    """Whether the active config leaves the tuned planner exact (no knob on its neighbour
    loop or its weight): then `astar_batch` gives what `astar` would, query by query."""
    return ak.active(NEIGHBOURS).is_exact and ak.active(WEIGHT).is_exact


def astar_batch(grid: GridMap, starts: Sequence[Cell] | np.ndarray,
                goals: Sequence[Cell] | np.ndarray, *, diagonal: bool = False,
                ties: str = "astar") -> PathBatch:
    """Exact tuned `astar` from ``starts[q]`` to ``goals[q]`` for every q in one compiled call:
    the same paths and expansions as `astar` (exact) query by query, without its cost per call.

    ``ties="last"``: on a 4-connected grid, equal (f, g) entries leave the open list last
    pushed first (`astar_kernels.astar_bucket`'s bucket queue, about twice as fast as the
    heap): paths as short, some of them other than `astar`'s (8-connected: `astar`'s).

    A query without a path is reported (``found``), not raised. The neighbour loop's counts
    go to the active run as `astar`'s do. Raises `InvalidCellError` for a cell off the map or
    blocked, `OptionError` for ``starts`` and ``goals`` of different lengths or other ``ties``.
    """
    if len(starts) != len(goals):
        raise OptionError(f"{len(starts)} starts but {len(goals)} goals; allowed: one goal per start")
    if diagonal is not False and diagonal is not True and type(diagonal) is not np.bool_:
        raise OptionError(f"diagonal {diagonal!r} is not allowed; allowed: True or False")
    if ties not in TIES:
        raise OptionError(f"ties {ties!r} is not allowed; allowed: {', '.join(TIES)}")
    src, dst = _indices(grid, starts, "start"), _indices(grid, goals, "goal")
    last = ties == "last"
    run = ak.current_run()
    if run is not None and run.observed:  # like `astar`'s calls in an observed run (hotspots)
        return run.call(FUNCTION_ID, _batch, grid, src, dst, bool(diagonal), last)
    return _batch(grid, src, dst, bool(diagonal), last)


TIES = ("astar", "last")  # `astar_batch`'s orders of equal (f, g) entries


def _indices(grid: GridMap, cells: Sequence[Cell] | np.ndarray, what: str) -> np.ndarray:
    """The `GridMap.padded_free` indices of free ``cells``, checked all at once; cell by cell
    (`GridMap.index_of`, whose error names ``what`` q and the cell) when one is not."""
    arr = None
    if isinstance(cells, np.ndarray):
        arr = cells
    elif all(type(c) is tuple and len(c) == 2 and type(c[0]) is int and type(c[1]) is int
             for c in cells):  # no bools, floats, numpy scalars: those get `index_of`'s words
        arr = np.array(cells, dtype=np.int64).reshape(-1, 2)
    if arr is not None and arr.ndim == 2 and arr.shape[1] == 2 and arr.dtype.kind in "iu":
        at = k.padded_indices(grid.padded_free, grid.padded_width, grid.rows, grid.cols,
                              np.ascontiguousarray(arr, dtype=np.int64))
        if len(at) == len(arr):
            return at
        cells = list(map(tuple, arr.tolist()))  # named as (row, col) pairs, not array rows
    return np.array([grid.index_of(c, f"{what} {q}") for q, c in enumerate(cells)],
                    dtype=np.int64)


def _batch(grid: GridMap, src: np.ndarray, dst: np.ndarray, diagonal: bool,
           last: bool) -> PathBatch:
    """`astar_kernels.astar_batch` over all queries (the heap grown, and the batch run again,
    where one overflowed), its neighbour counts recorded."""
    ws = workspace(grid)
    kernel = k.HEAP if not ws.integer(diagonal) else k.BUCKET if last else k.GRID
    heads = ws.bucket_heads() if kernel == k.BUCKET else ws.keys[:0]
    while True:
        if ws.gen + src.size >= _MAX_GEN:
            ws.restart()
        done, offsets, expansions, executed, entries, cells = k.astar_batch(
            grid.padded_free, ws.ints, ws.floats, ws.words, heads, ws.keys, ws.heap_capacity,
            grid.padded_width, src, dst, diagonal, kernel, ws.gen + 1)
        ws.gen += done
        if done == src.size:
            break
        ws.grow(2 * ws.heap_capacity)  # a query's heap overflowed: grow it, run them again
    ak.record(NEIGHBOURS, executed=int(executed), skipped=0, entries=int(entries))
    return PathBatch(cells, offsets, expansions, offsets[1:] > offsets[:-1])


def no_path(grid: GridMap, start: Cell, goal: Cell) -> str:
    """The words of the `NoPathError` for a query without a path."""
    where = f"map {grid.name!r}" if grid.name else f"{grid.rows}x{grid.cols} map"
    return f"no path from {start} to {goal} on the {where}"


def is_valid_path(grid: GridMap, cells: list[Cell] | np.ndarray, start: Cell, goal: Cell,
                  diagonal: bool = False) -> bool:
    """True when ``cells`` runs from start to goal through free cells by allowed single moves.

    Rejects paths that leave the map, cross a blocked cell, jump (a step that is not one
    allowed move, including standing still) or cut a corner on a diagonal move. Compiled: it
    is the endorse check of every approximate query, so it must cost little beside the search.
    """
    arr = np.ascontiguousarray(np.asarray(cells, dtype=np.int64).reshape(-1, 2))
    return bool(k.path_is_valid(grid.blocked, arr, int(start[0]), int(start[1]),
                                int(goal[0]), int(goal[1]), bool(diagonal)))


@ak.approximable(namespace=NAMESPACE)
def astar(grid: GridMap, start: Cell, goal: Cell, *, diagonal: bool = False,
          variant: str = "tuned") -> Path:
    """Plan a shortest path from ``start`` to ``goal`` (optimal and deterministic when exact).

    ``variant`` is ``"tuned"`` (binary heap) or ``"textbook"`` (open-list scan). Under an
    approxkit config the sites of this module apply; an approximate path that fails
    `is_valid_path` is replaced by an exact re-run (counted as a fallback). Raises
    `InvalidCellError` for a start or goal off the map or blocked, `NoPathError` when no
    path is found (an approximate planner may lose one), `OptionError` for a bad variant.
    """
    weight = ak.param("weight", 1.0, levels=(1.1, 1.25, 1.5, 2.0, 3.0), bounds=(1.0, None))
    path = _plan(grid, start, goal, diagonal, variant, weight, ak.active(NEIGHBOURS),
                 ak.active(OPEN_SCAN))[0]
    if path is None:
        raise NoPathError(no_path(grid, start, goal))
    return ak.endorse(path, check=lambda p: is_valid_path(grid, p.array, start, goal, diagonal))


FUNCTION_ID: str = astar.__approxkit_function__  # type: ignore[attr-defined]
