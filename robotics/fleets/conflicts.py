"""Every conflict between the timed paths of a fleet, found with numpy (after Stern et al. 2019).

A fleet's paths map robot names to one cell per time step from t = 0. Four kinds, after
Stern et al., "Multi-Agent Pathfinding: Definitions, Variants, and Benchmarks" (SoCS 2019),
with ``a[t]`` the cell of robot ``a`` at time ``t``:

``vertex``
    ``a[t] == b[t]``: two robots on the same cell at the same time. With ``clearance=k`` the
    robots conflict when their Chebyshev distance is at most ``k`` (``k = 1``: also on
    8-adjacent cells). ``cells`` = (a's cell, b's cell) at ``t``.
``swap``
    ``a[t] == b[t+1]`` and ``a[t+1] == b[t]`` with ``a[t] != a[t+1]``: the robots exchange
    cells, crossing the same edge in opposite directions during the step ``t -> t+1``.
    ``cells`` = the move of the first robot of ``robots``: ``(a[t], a[t+1])``.
``edge``
    ``a[t] == b[t]`` and ``a[t+1] == b[t+1]`` with ``a[t] != a[t+1]``: both traverse the same
    edge in the same direction in the step ``t -> t+1`` (Stern et al.'s edge conflict; waits
    are not edges, so two robots waiting together are vertex conflicts only). ``cells`` =
    ``(a[t], a[t+1])``.
``following``
    ``a[t+1] == b[t]`` with ``a[t] != a[t+1]``: robot ``a`` moves at ``t -> t+1`` into the cell
    ``b`` occupied at ``t`` (whether or not ``b`` has left it). ``cells`` = the follower's move
    ``(a[t], a[t+1])``, so the follower is the robot that was on ``cells[0]`` at ``t``.

As in Stern et al. the kinds overlap: an edge conflict is also a vertex conflict at ``t`` and
``t+1``, a swap is two following conflicts. ``clearance`` widens vertex conflicts only; the
move kinds compare exact cells. Move conflicts are reported at the time ``t`` the step starts.

At the goal: with ``at_goal="stay"`` a robot stays on its last cell until the longest path
ends; with ``"vanish"`` it exists only for ``t < len(path)`` and takes part in no later
conflict (a move conflict at ``t -> t+1`` needs both robots to exist at ``t`` and ``t+1``).

The search is compiled (`robotics.fleets.conflict_kernels`): a hash of (time, cell) over the
path cells, looked up once per cell (its clearance square) and move, so it costs about as much
as reading the paths; a `TimedPaths` reaches it without a conversion per robot.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from robotics.errors import FleetError, OptionError
from robotics.fleets import conflict_kernels as k
from robotics.fleets.paths import TimedPaths
from robotics.planning.grid import Cell

KINDS = ("vertex", "swap", "edge", "following")
AT_GOAL = ("stay", "vanish")


@dataclass(frozen=True, slots=True)
class Conflict:
    """One conflict: its ``kind``, the two ``robots`` (sorted names), the time ``t``, ``cells``."""

    kind: str
    robots: tuple[str, str]
    t: int
    cells: tuple[Cell, ...]

    def __str__(self) -> str:
        a, b = self.robots
        where = ", ".join(str(c) for c in self.cells)
        return f"{self.kind} conflict between {a!r} and {b!r} at t={self.t}, cells {where}"


def check_options(kinds: Iterable[str], clearance: int, at_goal: str) -> tuple[str, ...]:
    """Validate the shared conflict options; returns ``kinds`` as a tuple."""
    kinds = tuple(kinds)
    for kind in kinds:
        if kind not in KINDS:
            raise OptionError(f"unknown conflict kind {kind!r}; allowed: {', '.join(KINDS)}")
    if isinstance(clearance, bool) or not isinstance(clearance, int | np.integer) or clearance < 0:
        raise OptionError(f"clearance {clearance!r} is not allowed; expected an integer >= 0")
    if at_goal not in AT_GOAL:
        raise OptionError(f"at_goal {at_goal!r} is not allowed; expected 'stay' or 'vanish'")
    return kinds


def find_conflicts(
    paths: Mapping[str, Sequence[Cell] | np.ndarray],
    *,
    kinds: Iterable[str] = ("vertex", "swap"),
    clearance: int = 0,
    at_goal: str = "stay",
) -> list[Conflict]:
    """Every conflict of the requested ``kinds`` among ``paths``, sorted by (t, kind, robots, cells).

    ``paths`` maps robot names to cells, one per time step from t = 0: lists of ``(row, col)``
    tuples, integer arrays of shape ``(steps, 2)``, or a `TimedPaths` (the fast path: no
    validation or conversion per robot).
    """
    kinds = check_options(kinds, clearance, at_goal)
    flat = TimedPaths.of(paths).by_name()
    if len(flat) < 2 or not kinds:
        return []
    rows, cols = np.ascontiguousarray(flat.cells[:, 0]), np.ascontiguousarray(flat.cells[:, 1])
    options = (flat.offsets, at_goal == "stay", int(clearance), "vertex" in kinds,
               "swap" in kinds, "edge" in kinds, "following" in kinds)
    found = np.empty((max(1024, len(rows) // 8), 8), dtype=np.int64)
    n = k.conflicts(rows, cols, *options, found)
    if n > len(found):  # more than there was room for: again, with room for all
        found = np.empty((n, 8), dtype=np.int64)
        k.conflicts(rows, cols, *options, found)
    found = found[:n]
    # sorted by (t, kind, robots, cells): robots are numbered in the order of their names
    found = found[np.lexsort(found.T[[7, 6, 5, 4, 3, 2, 0, 1]])]
    names = flat.names
    return [
        Conflict(_KIND_NAMES[kind], (names[a], names[b]), t, ((r1, c1), (r2, c2)))
        for kind, t, a, b, r1, c1, r2, c2 in found.tolist()
    ]


def conflicts_after_replacing(
    paths: Mapping[str, Sequence[Cell] | np.ndarray],
    before: Iterable[Conflict],
    replaced: Iterable[str],
    *,
    kinds: Iterable[str] = ("vertex", "swap"),
    clearance: int = 0,
    at_goal: str = "stay",
) -> list[Conflict]:
    """`find_conflicts` of ``paths`` (the same list), for a plan made from one whose conflicts
    (with these options) were ``before`` by giving the robots ``replaced`` other paths (the
    others' paths the same): a repaired plan's check, with less work when it has no conflict.

    Two robots not replaced conflict exactly when they did before (their paths are the same;
    only conflicts of two robots staying on their goals depend on the other paths, through the
    time the longest ends, and two such robots also conflict the step the later one arrives),
    so when no conflict of ``before`` is between two of them, the plan has a conflict exactly
    when a replaced robot is in one: `conflict_kernels.touches` looks for that (only the cells
    near the replaced robots' look anything up: 4-7x less work than a whole search on the
    repaired warehouse fleets). Only when something is found is every conflict searched for
    (`find_conflicts`)."""
    kinds = check_options(kinds, clearance, at_goal)
    flat = TimedPaths.of(paths)
    changed = set(replaced)
    if not kinds or len(flat) < 2:
        return []
    unknown = changed - set(flat.positions)
    if unknown:
        raise FleetError(f"robot {sorted(unknown)[0]!r} was replaced but has no path")

    def everything() -> list[Conflict]:
        return find_conflicts(flat, kinds=kinds, clearance=clearance, at_goal=at_goal)

    if any(a not in changed and b not in changed for a, b in (c.robots for c in before)):
        return everything()  # (two robots not replaced are in a conflict)
    chosen = np.array(sorted(flat.positions[name] for name in changed), dtype=np.int64)
    rows, cols = np.ascontiguousarray(flat.cells[:, 0]), np.ascontiguousarray(flat.cells[:, 1])
    if chosen.size and k.touches(rows, cols, flat.offsets, chosen, at_goal == "stay",
                                 int(clearance), "vertex" in kinds, "swap" in kinds,
                                 "edge" in kinds, "following" in kinds):
        return everything()
    return []


_KIND_NAMES = {k.EDGE: "edge", k.FOLLOWING: "following", k.SWAP: "swap", k.VERTEX: "vertex"}


SMALL_FLEET = 16  # up to this many robots, `has_conflicts` checks in plain Python


def has_conflicts(
    paths: Mapping[str, Sequence[Cell]],
    *,
    kinds: Iterable[str] = ("vertex", "swap"),
    clearance: int = 0,
    at_goal: str = "stay",
) -> bool:
    """Whether `find_conflicts` would find anything, answered cheaply where it can be.

    A small fleet checked for vertex and swap conflicts without clearance is scanned step by
    step in Python (a set of cells and of moves per step), which costs far less than setting up
    the vectorised search; anything else asks `find_conflicts`.
    """
    kinds = check_options(kinds, clearance, at_goal)
    if clearance or not set(kinds) <= {"vertex", "swap"} or len(paths) > SMALL_FLEET:
        return bool(find_conflicts(paths, kinds=kinds, clearance=clearance, at_goal=at_goal))
    _, arrays = check_paths(paths)  # the same validation as find_conflicts
    tracks: list[list[Cell]] = [
        list(zip(a[:, 0].tolist(), a[:, 1].tolist(), strict=True)) for a in arrays
    ]
    if "vertex" in kinds:
        # two robots on one cell at one time: a repeated (t, cell) across the fleet...
        timed = [pair for p in tracks for pair in enumerate(p)]
        if len(set(timed)) < len(timed):
            return True
        # ...or, when robots stay at their goals, a robot on a goal after its owner arrived
        if at_goal == "stay" and _passes_a_kept_goal(tracks):
            return True
    if "swap" in kinds:  # a move x -> y at t and another robot's move y -> x at the same t
        moves = {(t, x, y) for p in tracks for t, (x, y) in enumerate(zip(p, p[1:], strict=False)) if x != y}
        if not moves.isdisjoint({(t, y, x) for t, x, y in moves}):
            return True
    return False


def _passes_a_kept_goal(tracks: list[list[Cell]]) -> bool:
    """Is any robot on another robot's goal at or after the time that robot arrived there?"""
    goals: dict[Cell, tuple[int, int]] = {}  # goal cell -> (arrival time, robot)
    for i, p in enumerate(tracks):
        if p[-1] in goals:
            return True  # two robots stay on one cell
        goals[p[-1]] = (len(p) - 1, i)
    for j, p in enumerate(tracks):
        for t, cell in enumerate(p):
            kept = goals.get(cell)
            if kept is not None and kept[1] != j and t >= kept[0]:
                return True
    return False


def check_paths(paths: Mapping[str, Sequence[Cell] | np.ndarray]) -> tuple[list[str], list[np.ndarray]]:
    """The robot names, sorted, and their paths as int64 arrays of shape (steps, 2); a
    `FleetError` names the robot whose name or path is not allowed. The one validation of
    `find_conflicts` and `has_conflicts` (`TimedPaths.of`)."""
    flat = TimedPaths.of(paths).by_name()
    return list(flat.names), [flat[name] for name in flat.names]
