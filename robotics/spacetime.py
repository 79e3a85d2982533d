"""Space-time A*: one robot's timed path through its waypoints around other robots' paths.

The robot moves one cell (or waits) per time step. `Reservations` holds what the other robots
occupy; the search avoids every conflict kind `robotics.conflicts` defines that the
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
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from robotics.astar import distance_field
from robotics.conflicts import check_options
from robotics.errors import NoPathError
from robotics.grid import Cell, GridMap

WAIT_AND_MOVES = ((0, 0), (-1, 0), (1, 0), (0, -1), (0, 1))
DIAGONALS = ((-1, -1), (-1, 1), (1, -1), (1, 1))


class Reservations:
    """What the other robots occupy, per time step, in the terms of the conflict kinds.

    ``paths`` are the other robots' timed paths; ``blocked`` are extra cells held at every
    time (prioritised planning reserves the starts of robots not planned yet). Vertex
    conflicts are always avoided (within ``clearance``); ``"swap"`` and ``"following"`` in
    ``kinds`` add their constraints; ``"edge"`` conflicts imply vertex ones.
    """

    def __init__(
        self,
        paths: Mapping[str, Sequence[Cell]] | None = None,
        *,
        at_goal: str = "stay",
        clearance: int = 0,
        kinds: Iterable[str] = ("vertex", "swap"),
        blocked: Iterable[Cell] = (),
    ) -> None:
        self.kinds = check_options(kinds, clearance, at_goal)
        self.at_goal, self.clearance = at_goal, int(clearance)
        self.vertex: set[tuple[int, Cell]] = set()  # (t, cell) within clearance of a robot
        self.exact: set[tuple[int, Cell]] = set()  # (t, cell) a robot is on
        self.moves: set[tuple[int, Cell, Cell]] = set()  # (t, u, v): a robot moves u -> v
        self.entered: set[tuple[int, Cell]] = set()  # (t, v): a robot moves into v at t -> t+1
        self.forever: dict[Cell, int] = {}  # cell held from this time on, for good
        self.last: dict[Cell, int] = {}  # last time a cell is held, when not forever
        self.static_from = 0
        for cell in blocked:
            self._hold_forever(tuple(cell), 0)  # type: ignore[arg-type]
        for path in (paths or {}).values():
            self._add(path)

    def _near(self, cell: Cell) -> list[Cell]:
        k = self.clearance
        r, c = cell
        return [(r + dr, c + dc) for dr in range(-k, k + 1) for dc in range(-k, k + 1)]

    def _hold_forever(self, cell: Cell, t: int) -> None:
        for near in self._near(cell):
            self.forever[near] = min(t, self.forever.get(near, t))

    def _add(self, path: Sequence[Cell]) -> None:
        cells = [(int(r), int(c)) for r, c in path]
        self.static_from = max(self.static_from, len(cells))
        for t, cell in enumerate(cells):
            self.exact.add((t, cell))
            for near in self._near(cell):
                self.vertex.add((t, near))
                self.last[near] = max(t, self.last.get(near, t))
        for t, (u, v) in enumerate(zip(cells, cells[1:], strict=False)):
            if u != v:
                self.moves.add((t, u, v))
                self.entered.add((t, v))
        if self.at_goal == "stay":
            self._hold_forever(cells[-1], len(cells) - 1)

    def occupied(self, t: int, cell: Cell) -> bool:
        """True when being on ``cell`` at ``t`` is a vertex conflict (within the clearance)."""
        held = self.forever.get(cell)
        return (held is not None and t >= held) or (t, cell) in self.vertex

    def may_be_at(self, t: int, cell: Cell, *, last: bool = False) -> bool:
        """True when being on ``cell`` at ``t`` conflicts with no reservation: no vertex
        conflict and (with ``"following"``) no robot entering ``cell`` at ``t -> t+1``.
        ``last`` with ``at_goal="vanish"``: the robot is gone after ``t``."""
        if self.occupied(t, cell):
            return False
        gone = last and self.at_goal == "vanish"
        return gone or "following" not in self.kinds or (t, cell) not in self.entered

    def step_allowed(self, t: int, u: Cell, v: Cell, *, last: bool = False) -> bool:
        """True when moving (or waiting) from ``u`` at ``t`` to ``v`` at ``t + 1`` conflicts with
        no reservation (``last`` as for `may_be_at`)."""
        if u != v:
            if "swap" in self.kinds and (t, v, u) in self.moves:
                return False
            if "following" in self.kinds and (t, v) in self.exact:
                return False
        return self.may_be_at(t + 1, v, last=last)

    def can_stay(self, t: int, cell: Cell) -> bool:
        """True when a robot may stay on ``cell`` from ``t`` on, for good, with no conflict."""
        return cell not in self.forever and self.last.get(cell, -1) < t


@dataclass(frozen=True)
class SpacetimePath:
    """A timed path (one cell per step from t = 0) and the number of states expanded."""

    cells: list[Cell]
    expansions: int


class _Phases:
    """The mission as phases: travel to waypoint k, then ``dwell`` forced waits, and so on."""

    def __init__(self, waypoints: Sequence[Cell], dwell: int) -> None:
        self.targets: list[Cell | None] = []  # a cell to reach, or None for one forced wait
        for k, cell in enumerate(waypoints):
            self.targets.append(cell)
            if k < len(waypoints) - 1:
                self.targets.extend([None] * dwell)
        self.done = len(self.targets)
        self.goal = waypoints[-1]

    def settle(self, phase: int, cell: Cell) -> int:
        """The phase after arriving on ``cell``: reached travel targets are passed."""
        while phase < self.done and self.targets[phase] == cell:
            phase += 1
        return phase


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
    wps = [grid.check_cell(w, f"waypoint {k}") for k, w in enumerate(waypoints)]
    phases = _Phases(wps, dwell)
    dist = _distance_maps(grid, set(wps), diagonal)
    heuristic = _heuristic(phases, dist)
    steps = WAIT_AND_MOVES + (DIAGONALS if diagonal else ())
    blocked, rows, cols = grid.blocked, grid.rows, grid.cols
    stay = res.at_goal == "stay"

    p0 = phases.settle(0, start)
    nodes: list[tuple[Cell, int, int, int]] = [(start, 0, p0, -1)]  # cell, t, phase, parent
    h0 = heuristic(p0, start)
    if not res.may_be_at(0, start, last=p0 == phases.done) or h0 == np.inf:
        raise NoPathError(f"no conflict-free path from {start} through {wps}: start unusable")
    heap: list[tuple[float, int, int]] = [(h0, 0, 0)]  # f, -t, node
    closed: set[tuple[Cell, int, int]] = set()
    expansions = 0
    while heap:
        _, _, node = heapq.heappop(heap)
        cell, t, phase, _ = nodes[node]
        key = (cell, min(t, res.static_from), phase)
        if key in closed:
            continue
        closed.add(key)
        expansions += 1
        if phase == phases.done and cell == phases.goal and (not stay or res.can_stay(t, cell)):
            return SpacetimePath(_unwind(nodes, node), expansions)
        if max_time is not None and t >= max_time:
            continue
        forced_wait = phase < phases.done and phases.targets[phase] is None
        for dr, dc in steps[:1] if forced_wait else steps:
            r, c = cell[0] + dr, cell[1] + dc
            if not (0 <= r < rows and 0 <= c < cols) or blocked[r, c]:
                continue
            if dr and dc and (blocked[cell[0] + dr, cell[1]] or blocked[cell[0], cell[1] + dc]):
                continue  # no corner cutting
            nxt = (r, c)
            new_phase = phases.settle(phase + 1, nxt) if forced_wait else phases.settle(phase, nxt)
            if not res.step_allowed(t, cell, nxt, last=new_phase == phases.done):
                continue
            if (nxt, min(t + 1, res.static_from), new_phase) in closed:
                continue
            h = heuristic(new_phase, nxt)
            if h == np.inf:
                continue
            nodes.append((nxt, t + 1, new_phase, node))
            heapq.heappush(heap, (t + 1 + h, -(t + 1), len(nodes) - 1))
    raise NoPathError(
        f"no conflict-free path from {start} through {wps}"
        + (f" arriving by t={max_time}" if max_time is not None else "")
        + " against the reservations"
    )


def _unwind(nodes: list[tuple[Cell, int, int, int]], node: int) -> list[Cell]:
    cells: list[Cell] = []
    while node >= 0:
        cells.append(nodes[node][0])
        node = nodes[node][3]
    return cells[::-1]


def _heuristic(phases: _Phases, dist: dict[Cell, np.ndarray]) -> Callable[[int, Cell], float]:
    """h(phase, cell): steps to the phase's target plus the rest of the mission (admissible)."""
    n, targets = phases.done, phases.targets
    rest = [0.0] * (n + 1)  # rest[p]: cost of phases p.. when p starts on the previous target
    for p in range(n - 1, 0, -1):
        target = targets[p]
        here = next(c for c in reversed(targets[:p]) if c is not None)
        rest[p] = rest[p + 1] + (1.0 if target is None else float(dist[target][here]))

    def h(phase: int, cell: Cell) -> float:
        if phase >= n:
            return float(dist[phases.goal][cell])
        target = targets[phase]
        if target is None:
            return rest[phase]
        return float(dist[target][cell]) + rest[phase + 1]

    return h


def _distance_maps(grid: GridMap, targets: set[Cell], diagonal: bool) -> dict[Cell, np.ndarray]:
    """A lower bound on the steps from every cell to each target (inf where unreachable).

    4-connected: the exact path cost is the number of steps. 8-connected: a diagonal step
    costs sqrt(2), so cost / sqrt(2) never exceeds the steps (admissible and consistent).
    """
    scale = 1 / math.sqrt(2) if diagonal else 1.0
    return {t: distance_field(grid, t, diagonal=diagonal) * scale for t in sorted(targets)}
