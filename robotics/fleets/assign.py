"""Task assignment: each robot to one goal, minimising the total true path cost.

The Hungarian method (scipy's `linear_sum_assignment`) on a robots x goals matrix of exact
path costs. One search from each goal fills its whole column (moves are symmetric), so the
matrix costs one search per goal, not one per pair; the searches are the fastest exact ones
(`robotics.planning.fields.field_matrix`: breadth-first on 4-connected grids, a two-queue
Dijkstra on octile ones), all in one compiled call.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from robotics.planning.fields import field_matrix
from robotics.planning.grid import Cell, GridMap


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
    """Exact path costs, robots x goals (inf where unreachable): one search per goal."""
    rows = [grid.check_cell(s, f"start {i}") for i, s in enumerate(starts)]
    cols = [grid.check_cell(g, f"goal {j}") for j, g in enumerate(goals)]
    if not rows or not cols:
        return np.full((len(rows), len(cols)), np.inf)
    return field_matrix(grid, _indices(grid, cols), _indices(grid, rows), diagonal=diagonal)


def _indices(grid: GridMap, cells: list[Cell]) -> np.ndarray:
    """`GridMap.padded_free` indices of valid cells."""
    return np.array([grid.cell_index(c) for c in cells], dtype=np.int64)


def assign(grid: GridMap, starts: Sequence[Cell], goals: Sequence[Cell], *,
           diagonal: bool = False) -> Assignment:
    """Assign robots (at ``starts``) to ``goals``, one goal each, minimising total path cost.

    Rectangular problems are fine: with more robots than goals some stay unassigned, with
    more goals some stay unused. Unreachable pairs are never assigned: the assignment first
    maximises the number of robots that get a reachable goal, then minimises the total cost.
    The same input always gives the same answer (ties are resolved by scipy's solver, which
    is deterministic). Raises `InvalidCellError` for a start or goal off the map or blocked.
    """
    costs = cost_matrix(grid, starts, goals, diagonal=diagonal)
    finite = np.isfinite(costs)
    if not finite.any():
        return Assignment({}, costs)
    # a penalty above any feasible total makes the solver prefer one more reachable pair
    penalty = float(costs[finite].sum()) + 1.0
    robots, chosen = linear_sum_assignment(np.where(finite, costs, penalty))
    pairs = {int(i): int(j) for i, j in zip(robots, chosen, strict=True) if finite[i, j]}
    return Assignment(pairs, costs)
