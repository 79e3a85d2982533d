"""Repair: make an independent fleet plan conflict-free with as few changes as possible.

Controlled approximation: find the conflicts, then repeatedly replan the robot in the most
conflicts (ties by name) with space-time A* (`robotics.fleets.spacetime`) against the current
paths of all others, until none is left. A replanned robot conflicts with nobody and later
replanning avoids it, so each robot is replanned at most once and robots that were in no
conflict keep their paths. When no conflicting robot can be replanned that way, fall back to
prioritised planning (revised prioritised planning after Cap et al. 2015: each robot avoids
the paths of the robots before it and the starts of those after it), first of the robots
that were in conflicts (the others keep their paths), then, if that fails, of every robot.
The second fallback is complete on well-formed instances (every leg has a path avoiding
every other robot's start and goal).

Speed: given the plan as a `TimedPaths`, for the usual missions (one goal each, a 4-connected
grid, no clearance) the whole targeted loop is one compiled call
(`robotics.fleets.repair_kernels.targeted`), with the same reservations and searches as the
loop here, so the same paths.
"""

from __future__ import annotations

import heapq
import threading
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from operator import attrgetter
from typing import Protocol

import numpy as np

from robotics.errors import NoPathError, RepairError
from robotics.fleets import repair_kernels as kernels
from robotics.fleets import spacetime_kernels
from robotics.fleets.conflicts import (
    SMALL_FLEET,
    Conflict,
    conflicts_after_replacing,
    find_conflicts,
    has_conflicts,
)
from robotics.fleets.paths import TimedPaths, replaced_paths
from robotics.fleets.reverse import ReverseDistances
from robotics.fleets.spacetime import (
    PRUNE_AFTER,
    Reservations,
    SpacetimePath,
    clean_forever,
    no_lazy_record,
    search_room,
    spacetime_astar,
    unreservable,
)
from robotics.fleets.spacetime_kernels import EMPTY, key_bound
from robotics.planning.grid import Cell, GridMap


class Mission(Protocol):
    """What repair needs of a robot (`robotics.Robot` is one): where it starts, what it visits."""

    @property
    def name(self) -> str: ...
    @property
    def start(self) -> Cell: ...
    @property
    def waypoints(self) -> tuple[Cell, ...]: ...
    @property
    def dwell(self) -> int: ...
    @property
    def goal(self) -> Cell: ...


@dataclass(frozen=True, kw_only=True)
class Repair:
    """A repaired plan: the paths, the conflicts of the plan before, the robots replanned (in
    order), the strategy that succeeded and the space-time A* expansions it took; ``timed``:
    the paths as a `TimedPaths` where repair had the plan before as one (a caller's check
    of the repaired plan reads them without a conversion), else None."""

    paths: Mapping[str, list[Cell]]
    conflicts_before: list[Conflict]
    repaired: tuple[str, ...] = ()
    strategy: str = "independent"
    expansions: int = 0
    timed: TimedPaths | None = field(default=None, compare=False, repr=False)


def repair_paths(
    grid: GridMap,
    robots: Sequence[Mission],
    before: Mapping[str, list[Cell]],
    *,
    kinds: tuple[str, ...],
    clearance: int,
    at_goal: str,
    diagonal: bool,
    conflicts: list[Conflict] | None = None,
    verify: bool = True,
    timed: TimedPaths | None = None,
) -> Repair:
    """Make the timed paths ``before`` of ``robots`` free of the conflicts ``kinds`` (with
    ``clearance`` and ``at_goal`` as for `find_conflicts`); see the module docstring.
    ``conflicts`` are those of ``before`` when the caller has found them already (with the
    same options): they are not searched for again. ``verify=False`` leaves out the final
    check that the repaired plan has no conflict, for a caller that checks it itself.
    ``timed``: ``before`` as a `TimedPaths`, when the caller has it (then no path is converted
    robot by robot).

    Raises `RepairError` when no conflict-free plan is found.
    """
    def conflicts_of(paths: Mapping[str, Sequence[Cell] | np.ndarray]) -> list[Conflict]:
        return find_conflicts(paths, kinds=kinds, clearance=clearance, at_goal=at_goal)

    if conflicts is not None:
        first = conflicts
    elif len(before) <= SMALL_FLEET and not has_conflicts(  # the cheap check first
            before, kinds=kinds, clearance=clearance, at_goal=at_goal):
        first = []
    else:
        first = conflicts_of(timed if timed is not None else before)
    if not first:
        return Repair(paths=replaced_paths(before, {}), conflicts_before=[])
    _check_repairable(robots, clearance, at_goal)
    by_name = {r.name: r for r in robots}
    work = [0]

    def replan(name: str, res: Reservations) -> SpacetimePath:
        robot = by_name[name]
        found = spacetime_astar(grid, robot.start, robot.waypoints, dwell=robot.dwell,
                                reservations=res, diagonal=diagonal)
        work[0] += found.expansions
        return found

    def reservations(paths: Mapping[str, Sequence[Cell] | np.ndarray],
                     blocked: Iterable[Cell] = ()) -> Reservations:
        return Reservations(paths, at_goal=at_goal, clearance=clearance, kinds=kinds,
                            blocked=blocked)

    replanned: dict[str, np.ndarray] = {}
    repaired, strategy = list[str](), "independent"
    compiled = None
    if timed is not None and not diagonal and not clearance:
        compiled = _targeted_compiled(grid, first, by_name, timed, replanned, repaired, kinds,
                                      at_goal)
    if compiled is not None:
        left, work[0] = compiled
    else:
        left = _targeted(first, replanned, repaired,
                         reservations(timed if timed is not None else before), replan)
    paths = replaced_paths(before, {n: list(zip(*a.T.tolist(), strict=True))
                                    for n, a in replanned.items()})
    final = None
    if repaired:
        strategy = "targeted"
        if timed is not None:  # the new paths as arrays: no path is converted again
            final = timed.replaced(replanned)
    if left:
        in_conflict = sorted({name for c in first for name in c.robots})
        fixed = {n: p for n, p in before.items() if n not in in_conflict}
        for fallback, group, keep in (
            ("prioritised-conflicting", in_conflict, fixed),
            ("prioritised-all", sorted(by_name), {}),
        ):
            planned = _prioritised(group, reservations(keep, [by_name[n].start for n in group]),
                                   by_name, replan)
            if planned is not None:
                paths, repaired, strategy = {**keep, **planned}, list(group), fallback
                final = None
                break
        else:
            raise RepairError(
                f"no conflict-free plan for robots {', '.join(map(repr, in_conflict))}: "
                "prioritised planning failed in every order tried"
            )
    remaining = []
    if verify:  # (the conflicts of the robots kept are known: those of `first`)
        remaining = conflicts_after_replacing(final if final is not None else paths, first,
                                              repaired, kinds=kinds, clearance=clearance,
                                              at_goal=at_goal)
    if remaining:
        raise RuntimeError(f"internal error: the repaired plan still has conflicts: {remaining[0]}")
    return Repair(paths=paths, conflicts_before=first, repaired=tuple(repaired),
                  strategy=strategy, expansions=work[0], timed=final)


def _targeted(
    conflicts: list[Conflict],
    paths: dict[str, np.ndarray],
    repaired: list[str],
    res: Reservations,
    replan: Callable[[str, Reservations], SpacetimePath],
) -> int:
    """Replan the robot in the most conflicts (ties: the smaller name) around all the others,
    until no conflict is left or no conflicting robot can be replanned; returns the number of
    conflicts left. The new paths go into ``paths``, their robots into ``repaired``; ``res``
    holds the current paths of all robots.

    A replanned path conflicts with no other path (the reservations hold them all), so the
    conflicts left are exactly the old ones without the replanned robot: they are dropped by
    robot, and `find_conflicts` is not run again (which would make the loop quadratic).
    """
    count = Counter(name for c in conflicts for name in c.robots)
    of_robot: dict[str, list[int]] = {}
    for i, c in enumerate(conflicts):
        for name in c.robots:
            of_robot.setdefault(name, []).append(i)
    alive = [True] * len(conflicts)
    left = len(conflicts)
    ranked = [(-n, name) for name, n in count.items()]  # a heap; entries older than a
    heapq.heapify(ranked)  # robot's count are dropped when they come up

    def most_first() -> Iterator[str]:
        """The robots in conflicts, the most first (ties: the smaller name); sorted only if
        the first cannot be replanned."""
        while -ranked[0][0] != count.get(ranked[0][1]):
            heapq.heappop(ranked)
        first = ranked[0][1]
        yield first
        yield from (n for n in sorted(count, key=lambda n: (-count[n], n)) if n != first)

    while left:
        for name in most_first():
            old = res.remove(name)
            try:
                paths[name] = replan(name, res).array
            except NoPathError:
                res.add(name, old)
                continue
            res.add(name, paths[name])
            repaired.append(name)
            break
        else:
            break  # no conflicting robot can be replanned around the others
        for i in of_robot[name]:
            if alive[i]:
                alive[i] = False
                left -= 1
                for other in conflicts[i].robots:
                    count[other] -= 1
                    if count[other]:
                        heapq.heappush(ranked, (-count[other], other))
                    else:
                        del count[other]
    return left


def _targeted_compiled(
    grid: GridMap,
    conflicts: list[Conflict],
    by_name: dict[str, Mission],
    timed: TimedPaths,
    paths: dict[str, np.ndarray],
    repaired: list[str],
    kinds: tuple[str, ...],
    at_goal: str,
) -> tuple[int, int] | None:
    """`_targeted` in one compiled call (`robotics.fleets.repair_kernels.targeted`: the fleet's
    reservations made and every replanning done there, on the same reservations, so the same
    paths) for the usual missions: on a 4-connected grid without clearance, every robot in
    the conflicts bound for one goal from a free start; returns (conflicts left, expansions),
    or None where that does not hold (the caller runs `_targeted`)."""
    names, index = timed.names, timed.positions
    involved = sorted({name for c in conflicts for name in c.robots})
    missions = [by_name[name] for name in involved]
    if any(len(m.waypoints) != 1 for m in missions):
        return None
    ends = np.array([(m.start, m.goal) for m in missions], dtype=np.int64).reshape(-1, 2)
    r, c = ends[:, 0], ends[:, 1]
    if not ((r >= 0) & (r < grid.rows) & (c >= 0) & (c < grid.cols)).all() or \
            grid.blocked[r, c].any():
        return None  # (`spacetime_astar` names the bad cell)
    cells = timed.cells
    if len(cells) and (timed.lengths.max() >= spacetime_kernels.MAX_TIME
                       or cells.min() < -spacetime_kernels.OFF
                       or cells.max() >= spacetime_kernels.OFF):
        return None  # (`Reservations` names the path it cannot hold)
    width = grid.padded_width
    at = np.array([index[name] for name in involved], dtype=np.int64)
    padded = (r + 1) * width + c + 1
    starts, goals = np.zeros(len(names), dtype=np.int64), np.zeros(len(names), dtype=np.int64)
    starts[at], goals[at] = padded[0::2], padded[1::2]
    rank = np.arange(len(names), dtype=np.int64)  # (the names are usually in order: known once)
    if timed.by_name() is not timed:
        rank[sorted(range(len(names)), key=names.__getitem__)] = rank.copy()
    pairs = np.array([(index[a], index[b]) for a, b in (c.robots for c in conflicts)],
                     dtype=np.int64).reshape(-1, 2)
    swap, following = "swap" in kinds, "following" in kinds
    bound = key_bound(len(timed.cells), len(names), 0, False, swap, following)
    size = 1 << max(10, (4 * bound).bit_length())
    keys, counts = _clean_table(size)
    with ReverseDistances(grid, goals[at[:1]], starts[at[:1]]) as fields:
        left, expansions, done, bounds, cells, keys, counts = kernels.targeted(
            timed.cells, timed.offsets, rank, starts, goals, pairs, keys, counts,
            grid.padded_free, width, clean_forever(grid), at_goal == "stay", swap, following,
            (no_lazy_record(), fields.record), search_room(grid),
            int(PRUNE_AFTER * grid.padded_free.size), spacetime_kernels.MAX_TIME)
    _TABLES.by_size[len(keys)] = keys, counts  # (clean again)
    if left == kernels.UNSUPPORTED:
        return None
    if left == kernels.TOO_LONG:  # (what `Reservations.add` raises in `_targeted`)
        raise unreservable(names[int(done[-1])], 0)
    for j, i in enumerate(done.tolist()):
        paths[names[i]] = cells[bounds[j]:bounds[j + 1]]
        repaired.append(names[i])
    return int(left), int(expansions)


_TABLES = threading.local()


def _clean_table(size: int) -> tuple[np.ndarray, np.ndarray]:
    """An empty reservation table of ``size`` slots (keys, counts) for the compiled loop, which
    leaves it empty again: one per size and thread, reused (a new one of a 1,000-robot fleet,
    3 MB, cost page faults in the pipeline; emptying it costs less, 4.1-4.3 against 4.7-5.2 ms
    for the pipeline's repair at seed 1222, and emptying it key by key more)."""
    tables: dict[int, tuple[np.ndarray, np.ndarray]] = getattr(_TABLES, "by_size", None) or {}
    _TABLES.by_size = tables
    table = tables.pop(size, None)
    if table is None:
        table = np.full(size, EMPTY, dtype=np.int64), np.zeros(size, dtype=np.int32)
    return table


def _prioritised(
    group: list[str],
    res: Reservations,
    by_name: dict[str, Mission],
    replan: Callable[[str, Reservations], SpacetimePath],
) -> dict[str, list[Cell]] | None:
    """Plan ``group`` in order around what ``res`` holds (the robots kept, and the starts of
    ``group``, blocked): each robot releases its own start, is planned, and is reserved."""
    planned: dict[str, list[Cell]] = {}
    for name in group:
        res.unblock(by_name[name].start)
        try:
            found = replan(name, res)
        except NoPathError:
            return None
        planned[name] = found.cells
        res.add(name, found.array)
    return planned


def _check_repairable(robots: Sequence[Mission], clearance: int, at_goal: str) -> None:
    """Conflicts between starts (and, with "stay", between goals) can never be repaired."""
    if not clearance and len(set(map(attrgetter("start"), robots))) == len(robots) and (
            at_goal != "stay" or len(set(map(attrgetter("goal"), robots))) == len(robots)):
        return  # no two on one cell (the usual case, seen without a search)
    names = [r.name for r in robots]

    def together(cells: list[Cell]) -> list[Conflict]:
        one_step = TimedPaths(names, np.array(cells, dtype=np.int64), np.arange(len(cells) + 1))
        return find_conflicts(one_step, kinds=("vertex",), clearance=clearance)

    starts = together([r.start for r in robots])
    goals = together([r.goal for r in robots]) if at_goal == "stay" else []
    for what, found in (("start", starts), ("stay on their goals", goals)):
        if found:
            a, b = found[0].robots
            raise RepairError(
                f"robots {a!r} and {b!r} {what} within clearance {clearance} "
                f"({found[0].cells[0]}, {found[0].cells[1]}); no plan can avoid that conflict"
            )
