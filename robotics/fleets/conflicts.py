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
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from itertools import chain

import numpy as np

from robotics.errors import FleetError, OptionError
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
    tuples, or integer arrays of shape ``(steps, 2)`` (the fast path: no conversion).
    """
    kinds = check_options(kinds, clearance, at_goal)
    names, arrays = check_paths(paths)
    if len(names) < 2 or not kinds:
        return []
    fleet = _Fleet(arrays, at_goal == "stay", int(clearance))
    found: list[Conflict] = []
    if "vertex" in kinds:
        found += _vertex(fleet, names)
    move_kinds = [k for k in ("swap", "edge", "following") if k in kinds]
    if move_kinds:
        found += _moves(fleet, names, move_kinds)
    found.sort(key=lambda c: (c.t, c.kind, c.robots, c.cells))
    return found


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
    `find_conflicts` and `has_conflicts`."""
    if not isinstance(paths, Mapping):
        raise FleetError(f"paths {paths!r} are not a mapping of robot name to cells")
    for name in paths:
        if not isinstance(name, str):
            raise FleetError(f"robot name {name!r} is not allowed; allowed: a string")
    names = sorted(paths)
    return names, [_as_array(name, paths[name]) for name in names]


def _as_array(name: str, path: Sequence[Cell] | np.ndarray) -> np.ndarray:
    """A path as an int64 array of shape (steps, 2), or `FleetError` naming the robot."""
    if isinstance(path, np.ndarray):
        arr = path
        if arr.ndim != 2 or arr.shape[1] != 2 or not np.issubdtype(arr.dtype, np.integer):
            raise FleetError(
                f"path of robot {name!r} is an array of shape {arr.shape} and dtype {arr.dtype}; "
                "expected integers of shape (steps, 2)"
            )
        arr = arr.astype(np.int64, copy=False)
    else:
        try:
            flat = np.fromiter(chain.from_iterable(path), dtype=np.float64)
        except (TypeError, ValueError):
            raise FleetError(
                f"path of robot {name!r} is not a sequence of (row, col) cells"
            ) from None
        if flat.size != 2 * len(path) or not np.array_equal(flat, np.floor(flat)):
            raise FleetError(
                f"path of robot {name!r} is not a sequence of (row, col) pairs of integers"
            )
        arr = flat.astype(np.int64).reshape(-1, 2)
    if arr.shape[0] == 0:
        raise FleetError(f"path of robot {name!r} is empty; expected at least its start cell")
    return arr


class _Fleet:
    """The paths as a (T, N) array of padded cell ids, plus the sorted vertex keys.

    A cell gets the id ``(row - row0 + pad) * width + (col - col0 + pad)`` with ``pad`` the
    clearance, so offsets within the clearance never wrap; id ``area`` marks an absent robot.
    The keys ``(t * (area + 1) + id, robot)`` are sorted once (each time row on its own, t being
    the major key) and every kind is found by searching them with sorted queries.
    """

    def __init__(self, arrays: list[np.ndarray], stay: bool, clearance: int) -> None:
        n = len(arrays)
        lengths = np.array([len(a) for a in arrays], dtype=np.int64)
        steps = int(lengths.max())
        pos = np.empty((n, steps, 2), dtype=np.int64)
        for i, arr in enumerate(arrays):
            pos[i, : len(arr)] = arr
            pos[i, len(arr):] = arr[-1]
        pad = clearance
        r0, c0 = pos[..., 0].min(), pos[..., 1].min()
        self.width = int(pos[..., 1].max() - c0) + 1 + 2 * pad
        height = int(pos[..., 0].max() - r0) + 1 + 2 * pad
        self.area = height * self.width
        self.origin = (int(r0) - pad, int(c0) - pad)
        self.ids = np.ascontiguousarray(
            ((pos[..., 0] - r0 + pad) * self.width + (pos[..., 1] - c0 + pad)).T
        )
        self.n, self.steps, self.pad = n, steps, pad
        self.span = span = self.area + 1
        self.shift = shift = max(1, (n - 1).bit_length())
        self.mask = (1 << shift) - 1
        if (steps * span) << shift >= 2**62:
            raise FleetError(
                f"paths too large to check: {n} robots x {steps} steps over a "
                f"{height}x{self.width} area"
            )
        t_index = np.arange(steps)[:, None]
        self.exists = np.ones((steps, n), dtype=bool) if stay else t_index < lengths[None, :]
        ids = self.ids if stay else np.where(self.exists, self.ids, self.area)
        keys = ((t_index * span + ids) << shift) | np.arange(n)[None, :]
        keys.sort(axis=1)
        flat = keys.ravel()
        self.prefix = flat >> shift  # t * span + id, sorted
        self.robot = flat & self.mask
        if not stay:
            present = self.prefix % span != self.area
            self.prefix, self.robot = self.prefix[present], self.robot[present]

    def cell(self, ident: np.ndarray) -> list[Cell]:
        r, c = np.divmod(ident, self.width)
        return list(zip((r + self.origin[0]).tolist(), (c + self.origin[1]).tolist(), strict=True))

    def lookup(self, query: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(query index, position) of every entry whose prefix equals the query's.

        ``query`` must be sorted (numpy's search is then cache-friendly, ~10x faster).
        """
        lo = np.searchsorted(self.prefix, query, side="left")
        hit = np.flatnonzero(lo < len(self.prefix))
        hit = hit[self.prefix[lo[hit]] == query[hit]]
        hi = np.searchsorted(self.prefix, query[hit], side="right")
        return _expand(hit, lo[hit], hi)


def _expand(index: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (index[i], p) for every p in range(lo[i], hi[i])."""
    counts = np.maximum(hi - lo, 0)
    total = int(counts.sum())
    starts = np.cumsum(counts) - counts
    within = np.arange(total) - np.repeat(starts, counts)
    return np.repeat(index, counts), np.repeat(lo, counts) + within


def _vertex(fleet: _Fleet, names: list[str]) -> list[Conflict]:
    """Pairs within Chebyshev distance ``clearance`` at the same time step."""
    pad, prefix, robot, ids = fleet.pad, fleet.prefix, fleet.robot, fleet.ids
    # offset (0, 0): runs of equal (t, cell); a run is sorted by robot
    i, j = _run_pairs(prefix)
    ts, ra, rb = [prefix[i] // fleet.span], [robot[i]], [robot[j]]
    # the other offsets: one half of the square, so each unordered pair is found once
    for dr in range(0, pad + 1):
        for dc in range(-pad, pad + 1):
            if dr == 0 and dc <= 0:
                continue
            q, p = fleet.lookup(prefix + dr * fleet.width + dc)
            ts.append(prefix[q] // fleet.span)
            ra.append(robot[q])
            rb.append(robot[p])
    t, a, b = np.concatenate(ts), np.concatenate(ra), np.concatenate(rb)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    return [
        Conflict("vertex", (names[x], names[y]), tt, (ca, cb))
        for x, y, tt, ca, cb in zip(
            lo.tolist(), hi.tolist(), t.tolist(), fleet.cell(ids[t, lo]), fleet.cell(ids[t, hi]),
            strict=True,
        )
    ]


def _moves(fleet: _Fleet, names: list[str], kinds: Sequence[str]) -> list[Conflict]:
    """Swap, edge and following conflicts of the steps t -> t+1 where both robots exist."""
    if fleet.steps < 2:
        return []
    ids, exists, span, n = fleet.ids, fleet.exists, fleet.span, fleet.n
    both = exists[:-1] & exists[1:]
    moving = both & (ids[:-1] != ids[1:])
    rows = np.arange(fleet.steps - 1)[:, None]
    robots = np.arange(n)[None, :]
    found: list[Conflict] = []

    def emit(kind: str, t: np.ndarray, mover: np.ndarray, other: np.ndarray) -> None:
        """Conflicts whose ``cells`` are the move of ``mover`` in the step t -> t+1."""
        u, v = fleet.cell(ids[t, mover]), fleet.cell(ids[t + 1, mover])
        lo, hi = np.minimum(mover, other).tolist(), np.maximum(mover, other).tolist()
        found.extend(
            Conflict(kind, (names[x], names[y]), tt, (cu, cv))
            for x, y, tt, cu, cv in zip(lo, hi, t.tolist(), u, v, strict=True)
        )

    if "swap" in kinds or "edge" in kinds:
        # robots crossing the same undirected edge {u, v} in the same step: sorted keys
        # (t, edge, robot) per row; a run of equal (t, edge) is a swap or an edge conflict
        small, large = _edge_ids(fleet, np.minimum(ids[:-1], ids[1:]), np.maximum(ids[:-1], ids[1:]))
        width = int(large.max()) + 1
        none = width * width  # the edge id of robots that do not move
        if ((fleet.steps * (none + 1)) << fleet.shift) >= 2**62:
            raise FleetError(f"paths too large to check: {n} robots x {fleet.steps} steps")
        edge = np.where(moving, small * width + large, none)
        keys = ((rows * (none + 1) + edge) << fleet.shift) | robots
        keys.sort(axis=1)
        flat = keys.ravel()
        prefix = flat >> fleet.shift
        i, j = _run_pairs(prefix, skip=prefix % (none + 1) == none)
        t, a, b = i // n, flat[i] & fleet.mask, flat[j] & fleet.mask
        same_way = ids[t, a] == ids[t, b]
        if "edge" in kinds:
            emit("edge", t[same_way], a[same_way], b[same_way])
        if "swap" in kinds:
            emit("swap", t[~same_way], a[~same_way], b[~same_way])
    if "following" in kinds:
        # each moving robot a's next cell as sorted keys (t * span + next cell, a), one row per
        # t, searched among the cells at t: the robots b that were there. Robots not moving
        # get the absent id, which matches nothing.
        target = np.where(moving, ids[1:], fleet.area)
        keys = ((rows * span + target) << fleet.shift) | robots
        keys.sort(axis=1)
        flat = keys.ravel()
        q, p = fleet.lookup(flat >> fleet.shift)
        t, a, b = q // n, flat[q] & fleet.mask, fleet.robot[p]
        keep = both[t, b]
        emit("following", t[keep], a[keep], b[keep])
    return found


def _edge_ids(
    fleet: _Fleet, small: np.ndarray, large: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Cell ids for edge keys: the padded ids, or dense ranks when those would overflow."""
    if ((fleet.steps * (fleet.span**2 + 1)) << fleet.shift) < 2**62:
        return small, large
    _, inverse = np.unique(np.concatenate([small.ravel(), large.ravel()]), return_inverse=True)
    half = small.size
    return inverse[:half].reshape(small.shape), inverse[half:].reshape(large.shape)


def _run_pairs(
    prefix: np.ndarray, skip: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Positions (i, j), i < j, in the same run of equal values of the sorted ``prefix``
    (runs whose values are marked in ``skip`` excepted)."""
    same = prefix[1:] == prefix[:-1]
    if skip is not None:
        same &= ~skip[1:]
    dup = np.flatnonzero(same)
    members = np.unique(np.concatenate([dup, dup + 1]))
    end = np.searchsorted(prefix, prefix[members], side="right")
    return _expand(members, members + 1, end)
