"""Fleets: robots with missions, independent (possibly approximate) planning, and repair.

`plan_fleet` plans each robot on its own, like the paper: one `robotics.astar` call per leg
(start -> waypoint 1 -> ... -> goal), legs joined, ``dwell`` repeated cells at every
intermediate waypoint (the room scene: meet at the table, wait for the handshake, go on).
All robots start at t = 0 and move one cell per step.

With ``repair=True`` the plan is made conflict-free with as few changes as possible
(controlled approximation): find the conflicts, then repeatedly replan the robot in the most
conflicts (ties by name) with space-time A* (`robotics.spacetime`) against the current paths
of all others, until none is left. A replanned robot conflicts with nobody and later
replanning avoids it, so each robot is replanned at most once and robots that were in no
conflict keep their paths. When no conflicting robot can be replanned that way, fall back to
prioritised planning (revised prioritised planning after Cap et al. 2015: each robot avoids
the paths of the robots before it and the starts of those after it), first of the robots
that were in conflicts (the others keep their paths), then, if that fails, of every robot.
The second fallback is complete on well-formed instances (every leg has a path avoiding
every other robot's start and goal).
"""

from __future__ import annotations

import operator
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

import approxkit as ak
from robotics.astar import astar
from robotics.conflicts import (
    SMALL_FLEET,
    Conflict,
    FleetError,
    check_options,
    find_conflicts,
    has_conflicts,
)
from robotics.errors import NoPathError, RoboticsError
from robotics.grid import Cell, GridMap
from robotics.spacetime import Reservations, spacetime_astar


class RepairError(RoboticsError):
    """No conflict-free plan was found (e.g. two robots start on, or stay on, the same cell)."""


@dataclass(frozen=True)
class Robot:
    """A robot named ``name`` at ``start`` that visits ``waypoints`` in order (the last is its
    goal) and waits ``dwell`` steps at each intermediate waypoint."""

    name: str
    start: Cell
    waypoints: tuple[Cell, ...]
    dwell: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise FleetError(f"robot name {self.name!r} is not allowed; expected a non-empty str")
        waypoints = tuple(self.waypoints)
        if not waypoints:
            raise FleetError(f"robot {self.name!r} has no waypoints; expected at least its goal")
        if isinstance(self.dwell, bool) or not isinstance(self.dwell, int) or self.dwell < 0:
            raise FleetError(f"dwell {self.dwell!r} of robot {self.name!r}: expected an int >= 0")
        try:
            object.__setattr__(self, "start", _cell(self.start))
            object.__setattr__(self, "waypoints", tuple(_cell(w) for w in waypoints))
        except FleetError as exc:
            raise FleetError(
                f"robot {self.name!r}: {exc}; start is a (row, col) cell and waypoints a "
                "sequence of cells, e.g. [(3, 4)]"
            ) from None

    @property
    def goal(self) -> Cell:
        return self.waypoints[-1]


@dataclass(frozen=True)
class Scenario:
    """One fleet problem: a map, its robots (unique names) and a label."""

    grid: GridMap
    robots: tuple[Robot, ...]
    name: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "robots", tuple(self.robots))
        _check_names(self.robots)

    def plan(self, **options: object) -> FleetPlan:
        """`plan_fleet` on this scenario's grid and robots."""
        return plan_fleet(self.grid, self.robots, **options)  # type: ignore[arg-type]


@dataclass(frozen=True)
class FleetPlan:
    """Timed paths (robot name -> one cell per step from t = 0) and how they were made.

    ``paths_before`` are the independently planned paths; with ``repair=True``
    ``conflicts_before`` are their conflicts, ``repaired`` the robots replanned (in order) and
    ``strategy`` one of ``independent``, ``targeted``, ``prioritised-conflicting``,
    ``prioritised-all``. ``lost`` names robots whose approximate planner lost a path and were
    planned exactly instead (repair mode only). ``expansions`` counts A* expansions of the
    independent planning per robot, ``repair_expansions`` those of space-time A*.
    """

    paths: dict[str, list[Cell]]
    at_goal: str
    paths_before: dict[str, list[Cell]]
    expansions: dict[str, int]
    conflicts_before: list[Conflict] | None = None
    repaired: tuple[str, ...] = ()
    strategy: str = "independent"
    lost: tuple[str, ...] = ()
    repair_expansions: int = 0
    costs: dict[str, int] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "costs", {n: len(p) - 1 for n, p in self.paths.items()})

    @property
    def cost(self) -> int:
        """Total path steps (moves and waits) over all robots."""
        return sum(self.costs.values())

    @property
    def cost_before(self) -> int:
        """Total path steps of the independent plan."""
        return sum(len(p) - 1 for p in self.paths_before.values())

    @property
    def makespan(self) -> int:
        """Steps until the last robot arrives."""
        return max(self.costs.values(), default=0)

    def conflicts(
        self, kinds: Iterable[str] = ("vertex", "swap"), clearance: int = 0
    ) -> list[Conflict]:
        """`find_conflicts` of these paths with this plan's ``at_goal``."""
        return find_conflicts(self.paths, kinds=kinds, clearance=clearance, at_goal=self.at_goal)


def plan_fleet(
    grid: GridMap,
    robots: Sequence[Robot],
    *,
    config: ak.Config | None = None,
    repair: bool = False,
    at_goal: str = "stay",
    diagonal: bool = False,
    variant: str = "tuned",
    kinds: Iterable[str] = ("vertex", "swap"),
    clearance: int = 0,
) -> FleetPlan:
    """Plan every robot independently (under ``config`` when given), then optionally repair.

    Each robot is planned under its own ``with ak.use(config):``; with ``config=None`` the
    config in force applies (exact unless the caller activated one). ``kinds``, ``clearance``
    and ``at_goal`` say which conflicts repair removes (vertex conflicts are always avoided by
    replanning). Raises `InvalidCellError` for a start or waypoint off the map or blocked,
    `NoPathError` when a leg has no path, `RepairError` when repair finds no conflict-free plan.
    """
    kinds = check_options(kinds, clearance, at_goal)
    robots = tuple(robots)
    _check_names(robots)
    for robot in robots:
        grid.check_cell(robot.start, f"start of robot {robot.name!r}")
        for k, w in enumerate(robot.waypoints):
            grid.check_cell(w, f"waypoint {k} of robot {robot.name!r}")
    paths: dict[str, list[Cell]] = {}
    expansions: dict[str, int] = {}
    lost: list[str] = []
    for robot in robots:
        try:
            paths[robot.name], expansions[robot.name] = _independent(
                grid, robot, config, diagonal, variant
            )
        except NoPathError as exc:
            if not (repair and config is not None):
                raise NoPathError(f"robot {robot.name!r}: {exc}") from exc
            with ak.exact():
                paths[robot.name], expansions[robot.name] = _independent(
                    grid, robot, None, diagonal, variant
                )
            lost.append(robot.name)
    if not repair:
        return FleetPlan(paths, at_goal, dict(paths), expansions)
    return _repair(grid, robots, paths, expansions, tuple(lost), kinds, clearance, at_goal,
                   diagonal)


def _independent(
    grid: GridMap, robot: Robot, config: ak.Config | None, diagonal: bool, variant: str
) -> tuple[list[Cell], int]:
    """The robot's legs planned with `astar` and joined, with the dwell at waypoints."""
    if config is None:
        return _legs(grid, robot, diagonal, variant)
    with ak.use(config):
        return _legs(grid, robot, diagonal, variant)


def _legs(grid: GridMap, robot: Robot, diagonal: bool, variant: str) -> tuple[list[Cell], int]:
    cells, expansions, here = [robot.start], 0, robot.start
    last = len(robot.waypoints) - 1
    for k, waypoint in enumerate(robot.waypoints):
        leg = astar(grid, here, waypoint, diagonal=diagonal, variant=variant)
        cells.extend(leg.cells[1:])
        expansions += leg.expansions
        if k < last:
            cells.extend([waypoint] * robot.dwell)
        here = waypoint
    return cells, expansions


def _repair(
    grid: GridMap,
    robots: tuple[Robot, ...],
    before: dict[str, list[Cell]],
    expansions: dict[str, int],
    lost: tuple[str, ...],
    kinds: tuple[str, ...],
    clearance: int,
    at_goal: str,
    diagonal: bool,
) -> FleetPlan:
    def conflicts_of(paths: dict[str, list[Cell]]) -> list[Conflict]:
        arrays = {n: np.array(p, dtype=np.int64) for n, p in paths.items()}  # the fast path
        return find_conflicts(arrays, kinds=kinds, clearance=clearance, at_goal=at_goal)

    if len(before) <= SMALL_FLEET and not has_conflicts(
            before, kinds=kinds, clearance=clearance, at_goal=at_goal):
        return FleetPlan(dict(before), at_goal, before, expansions, [], (), "independent", lost, 0)
    first = conflicts_of(before)
    if not first:
        return FleetPlan(dict(before), at_goal, before, expansions, [], (), "independent", lost, 0)
    _check_repairable(robots, clearance, at_goal)
    by_name = {r.name: r for r in robots}
    work = [0]

    def replan(name: str, res: Reservations) -> list[Cell]:
        robot = by_name[name]
        found = spacetime_astar(grid, robot.start, robot.waypoints, dwell=robot.dwell,
                                reservations=res, diagonal=diagonal)
        work[0] += found.expansions
        return found.cells

    def reservations(paths: dict[str, list[Cell]], blocked: Iterable[Cell] = ()) -> Reservations:
        return Reservations(paths, at_goal=at_goal, clearance=clearance, kinds=kinds,
                            blocked=blocked)

    paths, repaired, strategy = dict(before), list[str](), "independent"
    left = _targeted(first, paths, repaired, reservations(paths), replan)
    if repaired:
        strategy = "targeted"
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
                break
        else:
            raise RepairError(
                f"no conflict-free plan for robots {', '.join(map(repr, in_conflict))}: "
                "prioritised planning failed in every order tried"
            )
    remaining = conflicts_of(paths)
    if remaining:
        raise RuntimeError(f"internal error: the repaired plan still has conflicts: {remaining[0]}")
    return FleetPlan(paths, at_goal, before, expansions, first, tuple(repaired), strategy, lost,
                     work[0])


def _targeted(
    conflicts: list[Conflict],
    paths: dict[str, list[Cell]],
    repaired: list[str],
    res: Reservations,
    replan: Callable[[str, Reservations], list[Cell]],
) -> int:
    """Replan the robot in the most conflicts (ties: the smaller name) around all the others,
    until no conflict is left or no conflicting robot can be replanned; returns the number of
    conflicts left. ``paths`` and ``repaired`` are updated in place, ``res`` holds ``paths``.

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
    while left:
        for name in sorted(count, key=lambda n: (-count[n], n)):
            old = res.remove(name)
            try:
                paths[name] = replan(name, res)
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
                    if not count[other]:
                        del count[other]
    return left


def _prioritised(
    group: list[str],
    res: Reservations,
    by_name: dict[str, Robot],
    replan: Callable[[str, Reservations], list[Cell]],
) -> dict[str, list[Cell]] | None:
    """Plan ``group`` in order around what ``res`` holds (the robots kept, and the starts of
    ``group``, blocked): each robot releases its own start, is planned, and is reserved."""
    planned: dict[str, list[Cell]] = {}
    for name in group:
        res.unblock(by_name[name].start)
        try:
            planned[name] = replan(name, res)
        except NoPathError:
            return None
        res.add(name, planned[name])
    return planned


def _check_repairable(robots: tuple[Robot, ...], clearance: int, at_goal: str) -> None:
    """Conflicts between starts (and, with "stay", between goals) can never be repaired."""
    starts = find_conflicts({r.name: [r.start] for r in robots}, kinds=("vertex",),
                            clearance=clearance)
    goals = find_conflicts({r.name: [r.goal] for r in robots}, kinds=("vertex",),
                           clearance=clearance) if at_goal == "stay" else []
    for what, found in (("start", starts), ("stay on their goals", goals)):
        if found:
            a, b = found[0].robots
            raise RepairError(
                f"robots {a!r} and {b!r} {what} within clearance {clearance} "
                f"({found[0].cells[0]}, {found[0].cells[1]}); no plan can avoid that conflict"
            )


def _check_names(robots: Sequence[Robot]) -> None:
    seen: set[str] = set()
    for robot in robots:
        if not isinstance(robot, Robot):
            raise FleetError(f"{robot!r} is not a robotics.Robot")
        if robot.name in seen:
            raise FleetError(f"two robots are named {robot.name!r}; names must be unique")
        seen.add(robot.name)


def _cell(value: object) -> Cell:
    pair = tuple(value) if isinstance(value, Iterable) else ()
    try:
        if len(pair) == 2:
            return (operator.index(pair[0]), operator.index(pair[1]))
    except TypeError:
        pass
    raise FleetError(f"{value!r} is not a (row, col) cell of integers")
