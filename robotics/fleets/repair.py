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
"""

from __future__ import annotations

import heapq
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from operator import attrgetter
from typing import Protocol

import numpy as np

from robotics.errors import NoPathError, RepairError
from robotics.fleets.conflicts import SMALL_FLEET, Conflict, find_conflicts, has_conflicts
from robotics.fleets.paths import TimedPaths, replaced_paths
from robotics.fleets.spacetime import Reservations, SpacetimePath, spacetime_astar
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

    replanned: dict[str, SpacetimePath] = {}
    repaired, strategy = list[str](), "independent"
    left = _targeted(first, replanned, repaired,
                     reservations(timed if timed is not None else before), replan)
    paths = replaced_paths(before, {n: p.cells for n, p in replanned.items()})
    final = None
    if repaired:
        strategy = "targeted"
        if timed is not None:  # the new paths as arrays: no path is converted again
            final = timed.replaced({n: p.array for n, p in replanned.items()})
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
    if verify:
        remaining = conflicts_of(final if final is not None else paths)
    if remaining:
        raise RuntimeError(f"internal error: the repaired plan still has conflicts: {remaining[0]}")
    return Repair(paths=paths, conflicts_before=first, repaired=tuple(repaired),
                  strategy=strategy, expansions=work[0], timed=final)


def _targeted(
    conflicts: list[Conflict],
    paths: dict[str, SpacetimePath],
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
                paths[name] = replan(name, res)
            except NoPathError:
                res.add(name, old)
                continue
            res.add(name, paths[name].array)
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
