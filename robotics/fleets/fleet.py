"""Fleets: robots with missions and independent (possibly approximate) planning.

`plan_fleet` plans each robot on its own, like the paper: one `robotics.planning.astar` call
per leg (start -> waypoint 1 -> ... -> goal), legs joined, ``dwell`` repeated cells at every
intermediate waypoint (the room scene: meet at the table, wait for the handshake, go on).
All robots start at t = 0 and move one cell per step. With ``repair=True`` the independent
plan is then made conflict-free by `robotics.fleets.repair`.
"""

from __future__ import annotations

import operator
from collections.abc import Iterable, Mapping, Sequence
from contextlib import nullcontext
from dataclasses import dataclass, field
from itertools import chain
from operator import attrgetter

import numpy as np

import approxkit as ak
from robotics.errors import FleetError, NoPathError
from robotics.fleets.conflicts import Conflict, check_options, find_conflicts
from robotics.fleets.paths import PathLists, TimedPaths, path_steps, replaced_paths
from robotics.fleets.repair import repair_paths
from robotics.planning.astar import PathBatch, astar, astar_batch, no_path, planner_is_exact
from robotics.planning.grid import Cell, GridMap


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

    @classmethod
    def _unchecked(cls, name: str, start: Cell, goal: Cell) -> Robot:
        """The robot ``name`` from ``start`` to ``goal`` (one waypoint, no dwell), made without
        the checks of ``__init__``: for a caller whose name is a str and cells (int, int)
        tuples already (`robotics.plan_tasks`: a 1,000-robot fleet's robots in ~0.3 ms, not
        ~2 ms)."""
        robot = object.__new__(cls)
        fields = robot.__dict__
        fields["name"], fields["start"], fields["waypoints"], fields["dwell"] = (
            name, start, (goal,), 0)
        return robot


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


@dataclass(frozen=True, kw_only=True)
class FleetPlan:
    """Timed paths (robot name -> one cell per step from t = 0) and how they were made.

    ``paths`` and ``paths_before`` map names to lists of cells (a fleet planned in one call
    gives a `robotics.fleets.paths.PathLists`, which makes each list when it is read).

    ``paths_before`` are the independently planned paths; with ``repair=True``
    ``conflicts_before`` are their conflicts, ``repaired`` the robots replanned (in order) and
    ``strategy`` one of ``independent``, ``targeted``, ``prioritised-conflicting``,
    ``prioritised-all``. ``lost`` names robots whose approximate planner lost a path and were
    planned exactly instead (repair mode only). ``expansions`` counts A* expansions of the
    independent planning per robot, ``repair_expansions`` those of space-time A*.
    """

    paths: Mapping[str, list[Cell]]
    at_goal: str
    paths_before: Mapping[str, list[Cell]]
    expansions: dict[str, int]
    conflicts_before: list[Conflict] | None = None
    repaired: tuple[str, ...] = ()
    strategy: str = "independent"
    lost: tuple[str, ...] = ()
    repair_expansions: int = 0
    costs: dict[str, int] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "costs", path_steps(self.paths))

    @property
    def cost(self) -> int:
        """Total path steps (moves and waits) over all robots."""
        return sum(self.costs.values())

    @property
    def cost_before(self) -> int:
        """Total path steps of the independent plan."""
        return sum(path_steps(self.paths_before).values())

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
    planned = plan_independent(grid, robots, config=config, diagonal=diagonal, variant=variant,
                               replace_lost=repair)
    paths = planned.paths
    if not repair:
        return FleetPlan(paths=paths, at_goal=at_goal,
                         paths_before=replaced_paths(paths, {}),
                         expansions=planned.expansions)
    fixed = repair_paths(grid, robots, paths, kinds=kinds, clearance=clearance, at_goal=at_goal,
                         diagonal=diagonal, timed=planned.timed)
    return FleetPlan(paths=fixed.paths, at_goal=at_goal, paths_before=paths,
                     expansions=planned.expansions, conflicts_before=fixed.conflicts_before,
                     repaired=fixed.repaired, strategy=fixed.strategy, lost=planned.lost,
                     repair_expansions=fixed.expansions)


@dataclass(frozen=True)
class Independent:
    """Independently planned paths: as lists (``paths``; a `PathLists` of ``timed`` when
    planned in one call) and, when planned in one call, flat (``timed``), the expansions per
    robot and the robots whose approximate planner lost a path (planned exactly)."""

    paths: Mapping[str, list[Cell]]
    timed: TimedPaths | None
    expansions: dict[str, int]
    lost: tuple[str, ...] = ()


def plan_independent(
    grid: GridMap,
    robots: Sequence[Robot],
    *,
    config: ak.Config | None = None,
    diagonal: bool = False,
    variant: str = "tuned",
    replace_lost: bool = False,
    known: PathBatch | None = None,
    ties: str = "astar",
    ends: tuple[np.ndarray, np.ndarray] | None = None,
) -> Independent:
    """Every robot's path on its own, under ``config`` when given (see `plan_fleet`; cells are
    not validated here). Where the tuned planner is exact under the config, all legs of all
    robots of a fleet of at least `BATCH_MIN` robots are planned in one compiled call
    (`robotics.planning.astar.astar_batch`: the same paths), else robot by robot.
    ``replace_lost``: an approximate planner's lost path is planned exactly (named in
    ``lost``) instead of raising `NoPathError`.

    ``ties="last"``: where the tuned planner is exact under the config, every fleet is
    planned in one call with `astar_batch`'s ``ties="last"`` (as short, some paths not
    `astar`'s; `robotics.plan_tasks` plans so).

    ``known``: paths already searched by exact tuned A* with this ``diagonal`` and ``ties``,
    query q for ``robots[q]`` (`robotics.fleets.assign.Assignment.paths`). Where the tuned
    planner is exact under the config, a robot with one waypoint whose known path runs from
    its start to its goal gets that path and its expansions instead of a search: what the
    search would give (exact A* is deterministic). Any other known path is ignored.

    ``ends``: the robots' starts and goals as (n, 2) int arrays, where the caller has them and
    every robot has one waypoint (`robotics.plan_tasks`): not read from the robots again.
    """
    given = np.zeros(0, dtype=np.int64)
    if variant == "tuned":
        with ak.use(config) if config is not None else nullcontext():
            exact = planner_is_exact()
            batched = exact and (len(robots) >= BATCH_MIN or (robots and ties != "astar"))
            cells = (None if not (batched or (exact and known is not None))
                     else _ends(robots) if ends is None else _one_leg(robots, ends))
            if cells is not None and known is not None:
                given = _reusable(cells, known)
            legs = (_batched_legs(grid, robots, diagonal, known, given, ties, cells)
                    if batched and cells is not None else None)
        if legs is not None:
            return legs
    paths: dict[str, list[Cell]] = {}
    expansions: dict[str, int] = {}
    lost: list[str] = []
    for q, robot in enumerate(robots):
        if known is not None and q in given:
            at = known.cells[known.offsets[q]:known.offsets[q + 1]]
            paths[robot.name] = list(zip(at[:, 0].tolist(), at[:, 1].tolist(), strict=True))
            expansions[robot.name] = int(known.expansions[q])
            continue
        try:
            paths[robot.name], expansions[robot.name] = _independent(
                grid, robot, config, diagonal, variant
            )
        except NoPathError as exc:
            if not (replace_lost and config is not None):
                raise NoPathError(f"robot {robot.name!r}: {exc}") from exc
            with ak.exact():
                paths[robot.name], expansions[robot.name] = _independent(
                    grid, robot, None, diagonal, variant
                )
            lost.append(robot.name)
    return Independent(paths, None, expansions, tuple(lost))


BATCH_MIN = 16  # robots from which one compiled call plans them all (below: its setup costs more)


def _ends(robots: Sequence[Robot]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every robot's start and goal as (n, 2) int64 arrays and its number of legs, each read in
    one pass over the robots (a robot's cells are (int, int) tuples: `Robot` made them so)."""
    n = len(robots)
    legs = np.fromiter(map(len, map(attrgetter("waypoints"), robots)), np.int64, n)
    starts = np.fromiter(chain.from_iterable(map(attrgetter("start"), robots)), np.int64, 2 * n)
    goals = np.fromiter(chain.from_iterable(map(attrgetter("goal"), robots)), np.int64, 2 * n)
    return starts.reshape(n, 2), goals.reshape(n, 2), legs


def _one_leg(robots: Sequence[Robot],
             ends: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`_ends` of one-leg robots whose starts and goals their caller gave as ``ends``."""
    starts, goals = (np.asarray(cells, dtype=np.int64) for cells in ends)
    if starts.shape != (len(robots), 2) or goals.shape != starts.shape:
        raise FleetError(f"ends of shapes {starts.shape} and {goals.shape} for {len(robots)} "
                         "robots; expected (robots, 2) each")
    return starts, goals, np.ones(len(robots), dtype=np.int64)


def _reusable(ends: tuple[np.ndarray, np.ndarray, np.ndarray], known: PathBatch) -> np.ndarray:
    """The robots (of `_ends` ``ends``) whose known path is what planning would search: a
    one-leg robot's, from its start to its goal."""
    starts, goals, legs = ends
    if len(known.found) != len(legs):
        raise FleetError(f"{len(known.found)} known paths for {len(legs)} robots; expected "
                         "one query per robot")
    q = np.flatnonzero(known.found)
    first, last = known.cells[known.offsets[q]], known.cells[known.offsets[q + 1] - 1]
    return q[(first == starts[q]).all(axis=1) & (last == goals[q]).all(axis=1) & (legs[q] == 1)]


def _batched_legs(grid: GridMap, robots: Sequence[Robot], diagonal: bool,
                  known: PathBatch | None, given: np.ndarray, ties: str,
                  robot_ends: tuple[np.ndarray, np.ndarray, np.ndarray]) -> Independent:
    """All legs in one `astar_batch` (but those of robots ``given``, whose ``known`` paths
    they are), joined per robot with the dwell at waypoints; ``robot_ends`` are the robots'
    `_ends`."""
    at_starts, at_goals, legs = robot_ends
    ends = np.cumsum(legs)
    if ends[-1] != len(robots):  # legs between waypoints
        starts: list[Cell] = []
        goals: list[Cell] = []
        for robot in robots:
            starts.append(robot.start)
            starts.extend(robot.waypoints[:-1])
            goals.extend(robot.waypoints)
        at_starts = np.array(starts, dtype=np.int64).reshape(-1, 2)
        at_goals = np.array(goals, dtype=np.int64).reshape(-1, 2)
    if known is None or not given.size:
        batch = astar_batch(grid, at_starts, at_goals, diagonal=diagonal, ties=ties)
    else:
        first_leg = (ends - legs)[given]
        todo = np.ones(len(at_starts), dtype=bool)
        todo[first_leg] = False
        fresh_legs = np.flatnonzero(todo)
        fresh = astar_batch(grid, at_starts[fresh_legs], at_goals[fresh_legs],
                            diagonal=diagonal, ties=ties)
        batch = PathBatch.combined(len(at_starts), [(fresh, np.arange(fresh_legs.size),
                                                     fresh_legs), (known, given, first_leg)])
    if not batch.found.all():
        q = int(np.flatnonzero(~batch.found)[0])
        robot = robots[int(np.searchsorted(ends, q, side="right"))]
        start, goal = tuple(at_starts[q].tolist()), tuple(at_goals[q].tolist())
        raise NoPathError(f"robot {robot.name!r}: {no_path(grid, start, goal)}")
    names = list(map(attrgetter("name"), robots))
    if ends[-1] == len(robots):  # one leg each: the legs are the paths
        expansions = dict(zip(names, batch.expansions.tolist(), strict=True))
        timed = TimedPaths(names, batch.cells, batch.offsets)
    else:
        expansions = dict(zip(names, np.add.reduceat(batch.expansions, ends - legs).tolist(),
                              strict=True))
        off = batch.offsets
        parts: list[np.ndarray] = []
        lengths = []
        for robot, first in zip(robots, (ends - legs).tolist(), strict=True):
            pieces = [batch.cells[off[first]:off[first + 1]]]
            for leg in range(first + 1, first + len(robot.waypoints)):
                pieces.append(np.repeat(batch.cells[off[leg]:off[leg] + 1], robot.dwell, axis=0))
                pieces.append(batch.cells[off[leg] + 1:off[leg + 1]])
            parts += pieces
            lengths.append(sum(len(p) for p in pieces))
        timed = TimedPaths(names, np.concatenate(parts), np.concatenate([[0], np.cumsum(lengths)]))
    return Independent(PathLists(timed), timed, expansions)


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
