"""Task assignment: each robot to one goal, minimising the total true path cost.

The Hungarian method (scipy's `linear_sum_assignment`) on a robots x goals matrix of exact
path costs. One search from each goal fills its whole column (moves are symmetric), so the
matrix costs one search per goal, not one per pair; the searches are the fastest exact ones
(`robotics.planning.fields.field_matrix`: breadth-first on 4-connected grids, a two-queue
Dijkstra on octile ones), all in one compiled call.

Where a fleet pipeline's energy goes, the cost model and the solver are approximation sites
(stable ids, named in configs and docs):

- ``robotics.fleets.assign.cost_matrix:goals`` (loop): the loop of one exact search per goal.
  A goal the knob skips gets an estimated column. Where at least 2 `NEAR_PAIRS` goals are
  executed (a dense fleet: then these searches cost less than the executed ones), its
  `NEAR_PAIRS` nearest robots, and the skipped goals among each robot's `NEAR_PAIRS`
  nearest, get their exact cost from a search of a small neighbourhood
  (`robotics.planning.fields.nearest_costs`): in a crowded warehouse the assignment picks
  near pairs, and an estimate is worst there. Every other pair gets a
  lower bound: the Manhattan (octile) distance raised by the landmark (ALT) bounds of the
  `NEAREST` executed goals closest to it (their exact fields are landmarks: d(s, g) >=
  |d(L, s) - d(L, g)|) and by those searches' bounds (a pair a search did not reach is at
  least as far as its frontier), and inf exactly where the cells lie in different
  components, so reachability stays exact.
- ``robotics.fleets.assign.solve:candidates`` (param ``value:k``): solve on sparse candidate
  pairs, each robot's k cheapest goals and each goal's k cheapest robots (scipy's
  `min_weight_full_bipartite_matching`); where those pairs hold no full matching, or some
  robot reaches no goal, the dense exact solve.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import min_weight_full_bipartite_matching

import approxkit as ak
from robotics.errors import OptionError, TaskError
from robotics.planning.fields import field_matrix, lower_bounds, nearest_costs
from robotics.planning.grid import Cell, GridMap

GOALS = "robotics.fleets.assign.cost_matrix:goals"
CANDIDATES = "robotics.fleets.assign.solve:candidates"
NEAREST = 32  # executed goals whose fields bound each skipped goal's column
NEAR_PAIRS = 8  # nearest robots of each skipped goal (and goals of each robot) costed exactly
ak.declare(GOALS, "loop", tuple(ak.Modulo(r) for r in (0.75, 0.9, 0.95, 0.98)))
ak.declare(CANDIDATES, "param", (ak.Value(20),))


class Assignment(Mapping[int, int]):
    """Robot index -> goal index, with the cost matrix and what could not be assigned.

    - ``costs[i, j]``: exact path cost from start i to goal j (inf where unreachable);
    - ``cost``: the total cost of the assigned pairs;
    - ``unreachable``: every (robot, goal) pair with no path;
    - ``unassigned``: robots that got no goal (more robots than goals, or none reachable).
    """

    def __init__(self, pairs: dict[int, int], costs: np.ndarray) -> None:
        self._pairs = dict(sorted(pairs.items()))
        self.costs = costs
        self.cost = float(sum(costs[i, j] for i, j in self._pairs.items()))
        self.unreachable: list[tuple[int, int]] = [
            (int(i), int(j)) for i, j in np.argwhere(np.isinf(costs))
        ]
        self.unassigned: list[int] = [i for i in range(costs.shape[0]) if i not in self._pairs]

    def __getitem__(self, robot: int) -> int:
        return self._pairs[robot]

    def __iter__(self) -> Iterator[int]:
        return iter(self._pairs)

    def __len__(self) -> int:
        return len(self._pairs)

    def __repr__(self) -> str:
        return (f"Assignment({self._pairs}, cost={self.cost}, unassigned={self.unassigned}, "
                f"unreachable={len(self.unreachable)} pairs)")


def cost_matrix(grid: GridMap, starts: Sequence[Cell], goals: Sequence[Cell], *,
                diagonal: bool = False) -> np.ndarray:
    """Path costs, robots x goals (inf where unreachable): one exact search per goal, or,
    for the goals the ``:goals`` site skips, lower bounds (see the module docstring)."""
    rows = [grid.check_cell(s, f"start {i}") for i, s in enumerate(starts)]
    cols = [grid.check_cell(g, f"goal {j}") for j, g in enumerate(goals)]
    if not rows or not cols:
        return np.full((len(rows), len(cols)), np.inf)
    kept = np.zeros(len(cols), dtype=bool)
    kept[list(ak.loop(range(len(cols)), "goals"))] = True
    starts_at, goals_at = _indices(grid, rows), _indices(grid, cols)
    if kept.all():
        return field_matrix(grid, goals_at, starts_at, diagonal=diagonal)
    run, skip = np.flatnonzero(kept), np.flatnonzero(~kept)
    fields = field_matrix(grid, goals_at[run], np.concatenate([starts_at, goals_at[skip]]),
                          diagonal=diagonal)
    at_starts, at_skipped = fields[:len(rows)], fields[len(rows):]
    near = min(NEAREST, run.size)
    nearest = (np.argpartition(at_skipped, near - 1, axis=1)[:, :near] if near < run.size
               else np.broadcast_to(np.arange(run.size), (skip.size, run.size)))
    costs = np.empty((len(rows), len(cols)))
    costs[:, run] = at_starts
    bounds = lower_bounds(grid, np.array(rows), np.array(cols)[skip], diagonal=diagonal,
                          at_sources=at_starts, at_targets=at_skipped, nearest=nearest)
    # the near searches cost about 2 NEAR_PAIRS whole-map searches (each robot and skipped
    # goal searches until NEAR_PAIRS of the other side are found): in a sparse fleet each
    # covers a large share of the map, so they are spent only where the executed goals cost more
    dense = run.size >= 2 * NEAR_PAIRS
    costs[:, skip] = _near_exact(grid, bounds, starts_at, goals_at[skip], diagonal) if dense \
        else bounds
    return costs


def _near_exact(grid: GridMap, bounds: np.ndarray, starts_at: np.ndarray,
                skipped_at: np.ndarray, diagonal: bool) -> np.ndarray:
    """The skipped goals' columns: exact for the `NEAR_PAIRS` nearest pairs of each skipped
    goal and each robot, elsewhere ``bounds`` raised by those searches' own bounds."""
    by_goal, goal_reach = nearest_costs(grid, skipped_at, starts_at, NEAR_PAIRS,
                                        diagonal=diagonal)
    by_robot, robot_reach = nearest_costs(grid, starts_at, skipped_at, NEAR_PAIRS,
                                          diagonal=diagonal)
    exact = np.fmin(by_goal, by_robot.T)
    estimate = np.maximum(bounds, np.maximum(goal_reach[None, :], robot_reach[:, None]))
    return np.where(np.isfinite(exact), exact, estimate)


def _indices(grid: GridMap, cells: list[Cell]) -> np.ndarray:
    """`GridMap.padded_free` indices of valid cells."""
    return np.array([grid.cell_index(c) for c in cells], dtype=np.int64)


def solve(costs: np.ndarray) -> Assignment:
    """The assignment of least total cost for a robots x goals ``costs`` matrix (inf where a
    robot cannot reach a goal), by the Hungarian method; under the ``:candidates`` site on
    sparse candidate pairs (see the module docstring).

    Rectangular problems are fine: with more robots than goals some stay unassigned, with
    more goals some stay unused. Unreachable pairs are never assigned: the assignment first
    maximises the number of robots that get a reachable goal, then minimises the total cost.
    Deterministic (scipy's solvers are).
    """
    finite = np.isfinite(costs)
    if not finite.any():
        return Assignment({}, costs)
    knob = ak.active(CANDIDATES)
    if isinstance(knob, ak.Value):
        pairs = _sparse(costs, finite, _candidates(knob.x))
        ak.record(CANDIDATES, executed=int(pairs is not None), skipped=int(pairs is None))
        if pairs is not None:
            return Assignment(pairs, costs)
    # a penalty above any feasible total makes the solver prefer one more reachable pair
    penalty = float(costs[finite].sum()) + 1.0
    robots, chosen = linear_sum_assignment(np.where(finite, costs, penalty))
    pairs = {int(i): int(j) for i, j in zip(robots, chosen, strict=True) if finite[i, j]}
    return Assignment(pairs, costs)


def _candidates(x: float) -> int:
    if not (float(x).is_integer() and x >= 1):
        raise OptionError(f"candidates {x!r} per robot and goal is not allowed; allowed: an "
                          "integer >= 1")
    return int(x)


def _sparse(costs: np.ndarray, finite: np.ndarray, k: int) -> dict[int, int] | None:
    """The least-cost full matching of the robots on each robot's and each goal's ``k``
    cheapest pairs, or None when those pairs hold none (or a robot reaches no goal)."""
    n, m = costs.shape
    if n > m or not finite.any(axis=1).all():
        return None
    keep = np.zeros_like(finite)
    if k >= m:
        keep[:] = True
    else:
        keep[np.arange(n)[:, None], np.argpartition(costs, k, axis=1)[:, :k]] = True
    if k >= n:
        keep[:] = True
    else:
        keep[np.argpartition(costs, k, axis=0)[:k], np.arange(m)[None, :]] = True
    i, j = np.nonzero(keep & finite)
    # weights + 1: every candidate is an edge, even one of cost 0
    graph = csr_matrix((costs[i, j] + 1.0, (i, j)), shape=costs.shape)
    try:
        robots, chosen = min_weight_full_bipartite_matching(graph)
    except ValueError:  # the candidate pairs hold no full matching
        return None
    return {int(r): int(c) for r, c in zip(robots, chosen, strict=True)}


def assign(grid: GridMap, starts: Sequence[Cell], goals: Sequence[Cell], *,
           diagonal: bool = False) -> Assignment:
    """Assign robots (at ``starts``) to ``goals``, one goal each, minimising total path cost
    (`cost_matrix`, then `solve`). Raises `InvalidCellError` for a start or goal off the map
    or blocked, `TaskError` for two robots on one cell.
    """
    check_distinct("robots", starts)
    return solve(cost_matrix(grid, starts, goals, diagonal=diagonal))


def check_distinct(what: str, cells: Sequence[Cell]) -> None:
    """Raise `TaskError` naming the first two of ``what`` (robots, tasks) on one cell."""
    first: dict[tuple[int, ...], int] = {}
    for i, cell in enumerate(cells):
        try:
            key = tuple(int(v) for v in cell)
        except (TypeError, ValueError):
            continue  # not a cell at all: `cost_matrix` names it
        if key in first:
            raise TaskError(f"{what} {first[key]} and {i} are both at {key}; allowed: one per cell")
        first[key] = i
