"""Space-time A*: one robot's timed path through its waypoints around other robots' paths.

The robot moves one cell (or waits) per time step. `Reservations` holds what the other robots
occupy; the search avoids every conflict kind `robotics.fleets.conflicts` defines that the
reservations name (vertex always, within the clearance; swap; following), visits the
waypoints in order and waits ``dwell`` steps at each intermediate one, like the paths
`robotics.plan_fleet` joins from legs.

Goals and the prioritised-planning caveat: with ``at_goal="stay"`` a robot that has arrived
occupies its goal forever, so (a) a cell that another robot reaches and stays on is reserved
from its arrival on, for every later time, and a new path must not cross it after that; and
(b) the new robot may only *finish* on its goal at a time after which no other robot ever
comes there. Without (b) the new robot would sit in the way of a robot that passes later.
After the last reserved time the reservations no longer change, so states later than that
are merged with it: the search is finite and complete — it fails only when no path exists
against these reservations (prioritised planning itself stays incomplete: an earlier robot
may block a later one for good).

Speed (fleets of a thousand robots): the reservations are a compiled hash table that a robot's
path can be added to and removed from again (`Reservations.add` / `remove`), so repair builds
it once for the whole fleet (in one compiled call from the flat paths,
`robotics.fleets.spacetime_kernels.table_paths`); the search is compiled
(`robotics.fleets.spacetime_kernels`; `robotics.fleets.repair_kernels` runs repair's whole
loop of them in one call). A
search without a path would fill the whole space-time cone up to the last reservation (a
robot whose goal a later robot's stay cuts off); after `PRUNE_AFTER` work it prunes the
states that can no longer reach the goal, which changes no path found.
"""

from __future__ import annotations

import weakref
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from itertools import chain
from typing import Any

import numpy as np

from robotics.errors import FleetError, NoPathError
from robotics.fleets import spacetime_kernels as k
from robotics.fleets.conflicts import check_options
from robotics.fleets.paths import TimedPaths
from robotics.fleets.reverse import ReverseDistances
from robotics.fleets.reverse_kernels import record as reverse_record
from robotics.planning.field_kernels import lazy_fields
from robotics.planning.fields import LazyFields
from robotics.planning.grid import Cell, GridMap


class Reservations:
    """What the other robots occupy, per time step, in the terms of the conflict kinds.

    ``paths`` are the other robots' timed paths (name -> cells or an integer (steps, 2) array);
    ``blocked`` are extra cells held at every time (prioritised planning reserves the starts
    of robots not planned yet). Vertex conflicts are always avoided (within ``clearance``);
    ``"swap"`` and ``"following"`` in ``kinds`` add their constraints; ``"edge"`` conflicts
    imply vertex ones. `add`, `remove`, `block` and `unblock` change them in place, at the
    cost of one path, not of the fleet.
    """

    def __init__(
        self,
        paths: Mapping[str, Sequence[Cell] | np.ndarray] | None = None,
        *,
        at_goal: str = "stay",
        clearance: int = 0,
        kinds: Iterable[str] = ("vertex", "swap"),
        blocked: Iterable[Cell] = (),
    ) -> None:
        self.kinds = check_options(kinds, clearance, at_goal)
        self.at_goal, self.clearance = at_goal, int(clearance)
        self._swap, self._following = "swap" in self.kinds, "following" in self.kinds
        self._exact_tag = k.EXACT if self.clearance and self._following else k.VERTEX
        reach = range(-self.clearance, self.clearance + 1)
        self._square = [(dr, dc) for dr in reach for dc in reach]
        self._keys = np.full(1024, k.EMPTY, dtype=np.int64)
        self._counts = np.zeros(1024, dtype=np.int32)
        self._taken = 0  # slots in use, zero counts included
        self._paths: dict[str, np.ndarray] = {}  # robot -> its path, reserved by `add`
        self._fleet: dict[str, int] = {}  # robot -> i: path i of `_fleet_cells`, by `paths`
        self._fleet_cells, self._fleet_bounds = np.zeros((0, 2), dtype=np.int64), [0]
        self._lengths: Counter[int] = Counter()  # path lengths, for `static_from`
        self._longest = 0
        self._forever: dict[Cell, list[int]] = {}  # cell -> the times it is held from, for good
        self._dense: dict[tuple[int, int], np.ndarray] = {}  # padded `forever` per map shape
        self._written: dict[tuple[int, int], list[Any]] = {}  # the indices set in each
        for cell in blocked:
            self.block(cell)
        if paths:
            flat = paths if isinstance(paths, TimedPaths) else TimedPaths(
                list(paths), *_flat([_path_array(name, p) for name, p in paths.items()]))
            self._reserve(flat.names, flat.cells, flat.offsets)

    def _reserve(self, names: Sequence[str], cells: np.ndarray, offsets: np.ndarray) -> None:
        """Reserve the paths of robots ``names`` (not reserved yet), all in one go: path i is
        ``cells[offsets[i]:offsets[i + 1]]`` (`TimedPaths`' layout, without its checks, which
        the callers have made)."""
        lengths = np.diff(offsets)
        self._check_new(names, cells, offsets, lengths)
        if len(names) > 1 and not self._fleet:  # the fleet's: sliced only when removed
            self._fleet = dict(zip(names, range(len(names)), strict=True))
            self._fleet_cells, self._fleet_bounds = cells, offsets.tolist()
        else:
            bounds = offsets.tolist()
            for i, name in enumerate(names):
                self._paths[name] = cells[bounds[i]:bounds[i + 1]]
        self._lengths.update(lengths.tolist())
        self._longest = max(self._longest, int(lengths.max()))
        if self.at_goal == "stay":
            self._hold_goals(cells[offsets[1:] - 1], lengths - 1)
        self._make_room(self._key_bound(len(cells), len(names)))
        self._taken += k.table_paths(self._keys, self._counts, cells, offsets, self.clearance,
                                     self._exact_tag == k.EXACT, self._swap, self._following, 1)

    def _hold_goals(self, goals: np.ndarray, times: np.ndarray) -> None:
        """`_hold` the clearance squares of ``goals`` (an (n, 2) array) from ``times`` on, in one
        go: the fleet's goals when the reservations are made (before any padded array of
        them, `_forever_array`, exists: that is made from `_forever` when first asked for)."""
        if len(goals) == 1 or self._dense:  # a replanned robot's (`add`)
            for (r, c), t in zip(goals.tolist(), times.tolist(), strict=True):
                self._hold((r, c), t, +1)
            return
        forever, square = self._forever, self._square
        held = {(r, c): [t] for (r, c), t in zip(goals.tolist(), times.tolist(), strict=True)}
        if square == [(0, 0)] and not forever and len(held) == len(goals):
            forever.update(held)  # the usual case: no clearance, no two goals on one cell
        else:
            for (r, c), t in zip(goals.tolist(), times.tolist(), strict=True):
                for dr, dc in square:
                    forever.setdefault((r + dr, c + dc), []).append(t)

    # --- changing them ---------------------------------------------------------------------------
    def add(self, name: str, path: Sequence[Cell] | np.ndarray) -> None:
        """Reserve robot ``name``'s timed ``path`` (a name not reserved yet): what `_reserve`
        does for many paths, for one (repair adds a path per robot it replans: the fleet's
        arrays and numpy calls cost more than the path)."""
        arr = _path_array(name, path)
        steps = len(arr)
        self._check_new((name,), arr, (0, steps), (steps,))
        self._paths[name] = arr
        self._lengths[steps] += 1
        self._longest = max(self._longest, steps)
        if self.at_goal == "stay":
            self._hold((int(arr[-1, 0]), int(arr[-1, 1])), steps - 1, +1)
        self._path_table(arr, +1)

    def remove(self, name: str) -> np.ndarray:
        """Release robot ``name``'s path; returns it as an (steps, 2) array."""
        arr = self._paths.pop(name, None)
        if arr is None:
            i = self._fleet.pop(name, None)
            if i is None:
                raise FleetError(f"robot {name!r} has no reserved path")
            arr = self._fleet_cells[self._fleet_bounds[i]:self._fleet_bounds[i + 1]]
        self._lengths[len(arr)] -= 1
        if not self._lengths[len(arr)]:
            del self._lengths[len(arr)]
            if len(arr) == self._longest:
                self._longest = max(self._lengths, default=0)
        self._path_table(arr, -1)
        if self.at_goal == "stay":
            self._hold((int(arr[-1, 0]), int(arr[-1, 1])), len(arr) - 1, -1)
        return arr

    def block(self, cell: Cell) -> None:
        """Hold ``cell`` (and its clearance) at every time."""
        self._hold((int(cell[0]), int(cell[1])), 0, +1)

    def unblock(self, cell: Cell) -> None:
        """Undo one `block` of ``cell``."""
        self._hold((int(cell[0]), int(cell[1])), 0, -1)

    # --- asking them ---------------------------------------------------------------------------
    @property
    def static_from(self) -> int:
        """The time from which nothing but the cells held forever is reserved."""
        return self._longest

    def occupied(self, t: int, cell: Cell) -> bool:
        """True when being on ``cell`` at ``t`` is a vertex conflict (within the clearance)."""
        held = self._forever.get(cell)
        return (held is not None and t >= min(held)) or self._count(t, k.VERTEX, cell) > 0

    def may_be_at(self, t: int, cell: Cell, *, last: bool = False) -> bool:
        """True when being on ``cell`` at ``t`` conflicts with no reservation: no vertex
        conflict and (with ``"following"``) no robot entering ``cell`` at ``t -> t+1``.
        ``last`` with ``at_goal="vanish"``: the robot is gone after ``t``."""
        if self.occupied(t, cell):
            return False
        gone = last and self.at_goal == "vanish"
        return gone or not self._following or self._count(t, k.ENTERED, cell) == 0

    def step_allowed(self, t: int, u: Cell, v: Cell, *, last: bool = False) -> bool:
        """True when moving (or waiting) from ``u`` at ``t`` to ``v`` at ``t + 1`` conflicts with
        no reservation (``last`` as for `may_be_at`)."""
        if u != v:
            dr, dc = u[0] - v[0], u[1] - v[1]
            if self._swap and max(abs(dr), abs(dc)) == 1 and self._count(
                    t, k.MOVE0 + (dr + 1) * 3 + dc + 1, v) > 0:
                return False
            if self._following and self._count(t, self._exact_tag, v) > 0:
                return False
        return self.may_be_at(t + 1, v, last=last)

    def can_stay(self, t: int, cell: Cell) -> bool:
        """True when a robot may stay on ``cell`` from ``t`` on, for good, with no conflict."""
        if cell in self._forever:
            return False
        return not _has_code(*cell) or k.last_held(self._keys, self._counts, cell[0], cell[1], self.static_from) < t

    # --- internals -----------------------------------------------------------------------------
    def _count(self, t: int, tag: int, cell: Cell) -> int:
        r, c = cell
        if not (0 <= t < k.MAX_TIME and _has_code(r, c)):
            return 0
        return k.table_count(self._keys, self._counts, k.key(t, tag, r, c))

    def _check_new(self, names: Sequence[str], cells: np.ndarray,
                   offsets: np.ndarray | Sequence[int], lengths: np.ndarray | Sequence[int]) -> None:
        for name in names if self._paths or self._fleet else ():  # (no name twice in `names`)
            if name in self._paths or name in self._fleet:
                raise FleetError(f"robot {name!r} already has a reserved path")
        k_ = self.clearance

        def fits(a: np.ndarray) -> bool:
            return bool(a.min() - k_ >= -k.OFF and a.max() + k_ < k.OFF)

        if int(np.max(lengths)) < k.MAX_TIME and fits(cells):
            return  # the usual case, checked for all paths at once
        bad = next(n for i, n in enumerate(names) if lengths[i] >= k.MAX_TIME
                   or not fits(cells[offsets[i]:offsets[i + 1]]))
        raise unreservable(bad, k_)

    def _key_bound(self, cells: int, paths: int) -> int:
        """At most how many table keys ``paths`` paths of ``cells`` cells in all reserve."""
        return k.key_bound(cells, paths, self.clearance, self._exact_tag == k.EXACT, self._swap,
                           self._following)

    def _path_table(self, arr: np.ndarray, delta: int) -> None:
        """Add (``delta`` +1) or take back (-1) the keys of one path in one compiled call
        (`robotics.fleets.spacetime_kernels.table_path`)."""
        if delta > 0:
            self._make_room(self._key_bound(len(arr), 1))
        self._taken += k.table_path(self._keys, self._counts, arr, self.clearance,
                                    self._exact_tag == k.EXACT, self._swap, self._following,
                                    delta)

    def _make_room(self, new: int) -> None:
        """Keep the table at most half full with ``new`` more keys: a table 4x the live keys'."""
        if 2 * (self._taken + new) > len(self._keys):
            live = self._keys[(self._keys != k.EMPTY) & (self._counts > 0)]
            counts = self._counts[(self._keys != k.EMPTY) & (self._counts > 0)]
            size = 1 << max(10, (4 * (len(live) + new)).bit_length())
            self._keys = np.full(size, k.EMPTY, dtype=np.int64)
            self._counts = np.zeros(size, dtype=np.int32)
            self._taken = 0
            for count in np.unique(counts):  # re-insert, by count (usually all 1)
                self._taken += k.table_add(self._keys, self._counts, live[counts == count],
                                           int(count))

    def _hold(self, cell: Cell, t: int, delta: int) -> None:
        """Add (``delta`` +1) or take back (-1) a hold of ``cell``'s clearance square from t."""
        for dr, dc in self._square:
            near = (cell[0] + dr, cell[1] + dc)
            times = self._forever.setdefault(near, [])
            if delta > 0:
                times.append(t)
            else:
                times.remove(t)
                if not times:
                    del self._forever[near]
            for (rows, cols), dense in self._dense.items():
                if -1 <= near[0] <= rows and -1 <= near[1] <= cols:
                    index = (near[0] + 1) * (cols + 2) + near[1] + 1
                    dense[index] = min(times, default=k.NEVER)
                    self._written[rows, cols].append(index)

    def compiled(self, grid: GridMap) -> tuple[Any, ...]:
        """The reservations as the compiled search takes them, over ``grid``: ``(keys, counts,
        forever, stay, swap, following, exact_tag, static_from)`` (see
        `robotics.fleets.spacetime_kernels.search`)."""
        return (self._keys, self._counts, self._forever_array(grid), self.at_goal == "stay",
                self._swap, self._following, self._exact_tag, self.static_from)

    def _forever_array(self, grid: GridMap) -> np.ndarray:
        """`forever` as a padded array over ``grid`` (`robotics.planning.astar_kernels` layout), kept current."""
        dense = self._dense.get(grid.shape)
        if dense is None:
            dense, written = _never_array(grid, self)
            if self._forever:
                n = len(self._forever)  # (fromiter: a fleet's 1,000 goals in ~0.1 ms, not ~0.3)
                cells = np.fromiter(chain.from_iterable(self._forever), dtype=np.int64,
                                    count=2 * n).reshape(n, 2)
                held = np.fromiter(map(min, self._forever.values()), dtype=np.int64, count=n)
                r, c = cells[:, 0], cells[:, 1]
                on = (r >= -1) & (r <= grid.rows) & (c >= -1) & (c <= grid.cols)
                index = (r[on] + 1) * grid.padded_width + c[on] + 1
                dense[index] = held[on]
                written.append(index)
            self._dense[grid.shape] = dense
            self._written[grid.shape] = written
        return dense


def _never_array(grid: GridMap, owner: Reservations) -> tuple[np.ndarray, list[Any]]:
    """A padded array of `NEVER` over ``grid`` for ``owner`` and the list where the owner
    notes each index it sets: the array the grid's last Reservations (in this thread) had
    once that is gone, with the indices it noted set back (a stamp reset: filling the whole
    array took ~0.15 ms on the 500 x 500 map, more than a small repair's searches), else a
    new one (~1 ms of page faults there)."""
    spare = getattr(grid._local, "forever", None)
    if spare is not None and spare[1]() is None:
        dense: np.ndarray = spare[0]
        written: list[Any] = spare[2]
        for index in written:
            dense[index] = k.NEVER
        written.clear()
    else:
        dense, written = np.full(grid.padded_free.size, k.NEVER, dtype=np.int64), []
    grid._local.forever = (dense, weakref.ref(owner), written)
    return dense, written


def clean_forever(grid: GridMap) -> np.ndarray:
    """A padded array of `NEVER` over ``grid`` for a compiled caller that holds cells in it
    and sets them back before it returns (`robotics.fleets.repair_kernels.targeted`): made
    once per grid and thread (a new one cost ~1 ms of page faults on the 500 x 500 map)."""
    dense: np.ndarray | None = getattr(grid._local, "clean_forever", None)
    if dense is None:
        dense = grid._local.clean_forever = np.full(grid.padded_free.size, k.NEVER, dtype=np.int64)
    return dense


def unreservable(name: str, clearance: int) -> FleetError:
    """The error for robot ``name``'s path that the table cannot hold (too long, or cells too
    far out for a key)."""
    return FleetError(f"path of robot {name!r} cannot be reserved: allowed are fewer than "
                      f"{k.MAX_TIME} steps on cells within +-{k.OFF - clearance - 1}")


def _has_code(r: int, c: int) -> bool:
    return -k.OFF <= r < k.OFF and -k.OFF <= c < k.OFF


def _flat(arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Paths one after another and their offsets (`TimedPaths`' layout)."""
    lengths = np.array([len(a) for a in arrays], dtype=np.int64)
    return np.concatenate(arrays), np.concatenate([[0], np.cumsum(lengths)])


def _path_array(name: str, path: Sequence[Cell] | np.ndarray) -> np.ndarray:
    arr = np.asarray(path, dtype=np.int64)
    if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) == 0:
        raise FleetError(f"path of robot {name!r} is not a non-empty sequence of (row, col) cells")
    return arr


#: expansions, per cell of the padded map, after which a search prunes the states that can no
#: longer reach the goal (`robotics.fleets.spacetime_kernels.latest_times`: one pass over the
#: map, 10-35 ns a cell against 1-2 µs an expansion, measured on the two warehouse maps; so a
#: search pays for it only once it has done about as much work)
PRUNE_AFTER = 0.02
#: search nodes a search first makes room for (one that needs more goes on in 4x the room)
ROOM = 4096


@dataclass(frozen=True)
class SpacetimePath:
    """A timed path (one cell per step from t = 0) and the number of states expanded;
    ``array`` is the path as an (steps, 2) int64 array (what `Reservations.add` and
    `robotics.fleets.paths.TimedPaths` take without converting the cells)."""

    cells: list[Cell]
    expansions: int
    array: np.ndarray = field(compare=False, repr=False)


class _Phases:
    """The mission as phases: travel to waypoint k, then ``dwell`` forced waits, and so on."""

    def __init__(self, waypoints: Sequence[Cell], dwell: int) -> None:
        self.targets: list[Cell | None] = []  # a cell to reach, or None for one forced wait
        for i, cell in enumerate(waypoints):
            self.targets.append(cell)
            if i < len(waypoints) - 1:
                self.targets.extend([None] * dwell)
        self.done = len(self.targets)
        self.goal = waypoints[-1]


def spacetime_astar(
    grid: GridMap,
    start: Cell,
    waypoints: Sequence[Cell],
    *,
    dwell: int = 0,
    reservations: Reservations | None = None,
    diagonal: bool = False,
    max_time: int | None = None,
) -> SpacetimePath:
    """The earliest-arriving timed path from ``start`` through ``waypoints`` (in order, waiting
    ``dwell`` steps at each but the last) that conflicts with no reservation.

    Optimal in arrival time; deterministic (ties go to the later time, then first found, with
    neighbours tried as wait, up, down, left, right, then the diagonals). ``max_time`` bounds
    the arrival time. Raises `NoPathError` when no such path exists (within ``max_time``).
    """
    res = reservations if reservations is not None else Reservations()
    start = grid.check_cell(start, "start")
    if not waypoints:
        raise NoPathError("a mission needs at least one waypoint (its goal)")
    wps = [grid.check_cell(w, f"waypoint {i}") for i, w in enumerate(waypoints)]
    phases = _Phases(wps, dwell)
    static_from = res.static_from
    if (static_from + 1) * (phases.done + 1) >= 1 << (63 - k.CODE_BITS):
        raise NoPathError(
            f"mission of {phases.done} phases against reservations of {static_from} steps is "
            "too long to search"
        )
    unique = sorted(set(wps))
    index = {cell: i for i, cell in enumerate(unique)}
    tr = np.array([-1 if c is None else c[0] for c in phases.targets], dtype=np.int64)
    tc = np.array([-1 if c is None else c[1] for c in phases.targets], dtype=np.int64)
    tmap = np.array([-1 if c is None else index[c] for c in phases.targets], dtype=np.int64)
    sources = np.array([grid.cell_index(c) for c in unique])
    with _distances(grid, sources, _aims(grid, start, phases, unique), diagonal) as fields:
        records = (fields.record, _NO_REVERSE()) if diagonal else (no_lazy_record(), fields.record)
        mission = (tr, tc, tmap, _rest(grid, phases, fields, index, diagonal), records,
                   index[phases.goal])
        room, expansions = search_room(grid), 0
        while True:
            n, work, path = k.search(
                res.compiled(grid), mission, grid.padded_free, grid.padded_width, start[0],
                start[1], diagonal, -1 if max_time is None else int(max_time),
                int(PRUNE_AFTER * grid.padded_free.size), room,
            )
            expansions += work
            if n != k.GROW:
                break
            room = k.grown(room, 4)  # the search goes on where it stopped, with more room
    if n == k.START_UNUSABLE:
        raise NoPathError(f"no conflict-free path from {start} through {wps}: start unusable")
    if n < 0:
        raise NoPathError(
            f"no conflict-free path from {start} through {wps}"
            + (f" arriving by t={max_time}" if max_time is not None else "")
            + " against the reservations"
        )
    rows, cols = path.T.tolist()
    return SpacetimePath(list(zip(rows, cols, strict=True)), expansions, path)


def search_room(grid: GridMap) -> tuple[np.ndarray, ...]:
    """The calling thread's room for `ROOM` nodes of a search on ``grid``
    (`robotics.fleets.spacetime_kernels.room`), made once and reused: making it anew for
    every search (its `latest_times` array has one entry per cell) cost more than a small
    search. A search that grows it works in a grown copy; this one stays as it is."""
    room: tuple[np.ndarray, ...] | None = getattr(grid._local, "room", None)
    if room is None or room[0].size != ROOM:
        room = grid._local.room = k.room(ROOM, np.empty(grid.padded_free.size, dtype=np.int64))
    room[-1][:] = 0  # a new search
    return room


def _distances(grid: GridMap, sources: np.ndarray, aims: np.ndarray,
               diagonal: bool) -> LazyFields | ReverseDistances:
    """Exact distances to the waypoints, searched as far as asked: lazy octile fields, or on
    4-connected grids reverse searches aimed at where the robot sets out to each waypoint."""
    if diagonal:
        return LazyFields(grid, sources, diagonal=True)
    return ReverseDistances(grid, sources, aims)


def _aims(grid: GridMap, start: Cell, phases: _Phases, unique: list[Cell]) -> np.ndarray:
    """For each waypoint of ``unique``, the cell the robot sets out from towards it first."""
    first: dict[Cell, Cell] = {}
    here = start
    for target in phases.targets:
        if target is not None:
            first.setdefault(target, here)
            here = target
    return np.array([grid.cell_index(first[c]) for c in unique], dtype=np.int64)


@cache
def no_lazy_record() -> tuple[np.ndarray, ...]:
    """The lazy-fields record a 4-connected search passes and never reads (made once)."""
    return lazy_fields(np.zeros(1, dtype=np.uint8), 0, True)


@cache
def _NO_REVERSE() -> tuple[np.ndarray, ...]:  # noqa: N802 - a constant, made on first use
    """The reverse-search record an octile search passes and never reads."""
    return reverse_record(1, 1, 0)


def _rest(grid: GridMap, phases: _Phases, fields: LazyFields | ReverseDistances,
          index: dict[Cell, int], diagonal: bool) -> np.ndarray:
    """rest[p]: the least steps of phases p.. when phase p starts on the previous target."""
    n, targets = phases.done, phases.targets
    rest = np.zeros(n + 1)
    for p in range(n - 1, 0, -1):
        target = targets[p]
        here = next(c for c in reversed(targets[:p]) if c is not None)
        step = 1.0 if target is None else k.steps(
            fields.distance(index[target], grid.cell_index(here)), diagonal)
        rest[p] = rest[p + 1] + step
    return rest
