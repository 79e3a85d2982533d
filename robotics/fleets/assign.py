"""Task assignment: each robot to one goal, minimising the total true path cost.

Two exact methods, the same optimum:

- `assign` / `assign_tasks` (what `robotics.plan_tasks` runs): a lazy method that searches
  only where the optimum needs exact costs — small searches around every robot and goal,
  lower bounds (Manhattan / octile, the map's landmarks) for every other pair, a sparse Hungarian
  method with its LP duals (`robotics.fleets.assign_kernels`), and exact costs for the
  pairs the duals cannot rule out (see `assign_tasks`). The duals prove the result optimal.
  The landmark bounds come from `robotics.planning.fields.map_landmarks`: exact fields of 64
  landmarks, searched once per map and kept with it (the first fleet on a map pays for them,
  ~1 s on the 500 x 500 warehouse; every later one gets them for a look-up).
- `cost_matrix` + `solve`: the dense method, one whole-map search per goal (the fastest
  exact ones, `robotics.planning.fields.field_matrix`) and the Hungarian method on the
  full matrix (scipy's `linear_sum_assignment`): the reference the lazy method is tested
  and benchmarked against.

Where a fleet pipeline's energy goes the assignment is an approximation site (stable id,
named in configs and docs):

- ``robotics.fleets.assign.assign_tasks:gap`` (param ``value:g``, 0 <= g < 1): the solver's
  stopping rule. The lazy method stops once its matching costs at most 1 + g times its
  proven lower bound on the optimum, instead of proving it optimal: fewer exact costs and
  solves, total cost within g of the optimum (a guarantee, not an estimate). Under
  ``:estimate`` or ``:candidates`` it does not apply: not consulted, not recorded as run.
- ``robotics.fleets.assign.assign_tasks:estimate`` (param ``value:k``, k >= 0): the cost
  model. Exact costs only for each robot's and task's k nearest pairs (small searches);
  every other pair keeps its lower bound (Manhattan / octile, frontiers, landmarks), also
  where the solve chooses it: no exact costs where the duals ask for them, no certificate.
  The assignment's ``cost`` is then the model's (a lower bound on the true total), and
  ``bounded`` names the robots whose pair only has its bound.
  ``value:0`` is the cheap end: no searches at all. Every pair costs its bound from the
  Manhattan / octile distance and the map's landmarks, and the assignment is the optimum
  of the bounds: where a component has at most `DENSE_PAIRS` pairs (`DENSE_VERIFIED` under
  ``:verify``, whose rounds solve again), by the Hungarian
  method on every pair's bound (`bound_matrix`); above, the solve starts on each robot's
  and task's `BOUNDED` nearest pairs (free rows first matched by augmenting row reduction,
  `robotics.fleets.assign_kernels.reduce_rows`), rows it cannot match (Hall's condition
  fails) get bounded pairs to their `WIDE` nearest free goals, and column generation adds
  each row's `PRICED` pairs whose bounds undercut the duals most, until none does.
- ``robotics.fleets.assign.assign_tasks:verify`` (param ``value:r``, integer r >= 1): under
  ``:estimate`` or ``:candidates`` (without them not consulted, not recorded as run: the
  exact method verifies every chosen pair anyway),
  r rounds of checking the pairs the solve chose: each chosen pair that still costs its
  bound gets its exact cost (one exact A* search per pair, `astar_batch`), and the model
  is solved again (the dense route: the Hungarian method on the updated matrix; the sparse
  route: column generation warm from the last duals and matching). Where a round finds no
  chosen pair at its bound the assignment is optimal on the true costs (the model is below
  them everywhere and exact on the matching) and the rounds stop early; ``bounded`` names
  the robots whose pair still has only its bound after the last round. The solve picks
  exactly the pairs whose bounds are loosest, so a few rounds remove most of the bounds'
  error (measured: docs/benchmarks.md). The site's exact level runs no rounds: the
  estimate alone, as before.
- ``robotics.fleets.assign.assign_tasks:candidates`` (param ``value:k``, integer k >= 1): the
  solver. An approximate solve on a fixed sparse set of candidate pairs instead of column
  generation: each robot's (row's) ``k`` nearest goals by lower bound
  (`robotics.planning.fields.nearest_pairs`, found without bounding every pair) and one
  pair of a matching of near pairs along a Z-order curve (`_curve_matching`: so that every
  row can be matched, no widening), at the cost model's costs (without ``:estimate`` the
  bounds, as under ``:estimate=value:0``: no searches), solved by an eps-scaling auction
  (Bertsekas; `robotics.fleets.assign_kernels.auction`; one phase where a component has
  more goals than robots) to eps `EPS`: its total is within n * `EPS` of the optimum on the
  candidates (a guarantee on the restricted problem; the pairs left out are not priced, so
  none on the whole). Components of at most `DENSE_CANDIDATES` pairs (without searches) are
  solved whole instead, as under ``:estimate=value:0`` (cheaper there, and the optimum of
  every pair's bound). Under ``:verify`` its rounds re-solve on the same candidates. The
  model's optimum loses little for k >= 32 on the 500 x 500 warehouse (measured:
  docs/benchmarks.md), at a fraction of column generation's time.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import AbstractContextManager, nullcontext

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse import csr_matrix
from scipy.spatial import cKDTree

import approxkit as ak
from robotics.errors import OptionError, TaskError
from robotics.fleets import assign_kernels as kernels
from robotics.planning.astar import PathBatch, astar_batch
from robotics.planning.fields import (
    best_pairs_below,
    bound_matrix,
    component_labels,
    field_matrix,
    map_landmarks,
    nearest_pairs,
    pair_bounds,
    sparse_costs,
)
from robotics.planning.grid import Cell, GridMap

GAP = "robotics.fleets.assign.assign_tasks:gap"
NEAR = 8  # nearest pairs per robot and per goal costed exactly first
PRICED = 4  # pairs per row that join the solve per pricing (partial pricing)
REACH = 2.0  # a row costs its bounded pairs up to this times its chosen pair's bound
TOL = 1e-9  # float slack of the duals (octile costs a + b sqrt 2; 4-connected: integers)
BOUNDED = 8  # under ``:estimate=value:0``: nearest pairs per robot and per goal at their bound
WIDE = 4  # ... and the free goals a robot the solve cannot match gets, at their bound
#: under ``:estimate=value:0``, components of at most this many pairs (rows x columns) are
#: solved whole, on every pair's bound (`bound_matrix` + scipy's Hungarian method): faster
#: there than column generation (measured on the 500 x 500 warehouse: 1.7 against 5 ms at
#: 200 robots); above it the column generation's sparse solve is
DENSE_PAIRS = 400_000
#: ... but under ``:verify`` (rounds that solve again) at most this many: there every round
#: solves the dense route cold (scipy's Hungarian method) while column generation starts warm
#: from the last round's duals and matching (measured, `VERIFIED`'s whole pipeline, CPU, on
#: both warehouse maps: the dense route faster up to 130-160 robots, column generation
#: 1.0-2.1x faster at 200)
DENSE_VERIFIED = 25_000
#: under ``:candidates``: the auction's eps (its total is within n * EPS of the optimum on
#: the candidate pairs), the eps of its first phase and the factor between phases (measured
#: on the 500 x 500 warehouse's 1,000 robots: the fewest bids among 1-64 and 4-8)
EPS, START, SCALE = 1.0, 64.0, 8.0
#: under ``:candidates`` without searches, components of at most this many pairs are solved
#: whole as under ``:estimate=value:0`` (every pair's bound, the Hungarian method): cheaper
#: there (measured on the 500 x 500 warehouse, CPU, cost model + solve: 0.23 against 0.50 ms
#: at 50 robots, 0.66 / 0.95 at 100, 1.26 / 1.32 at 140, 2.3 / 1.7 at 200)
DENSE_CANDIDATES = 20_000
ak.declare(GAP, "param", tuple(ak.Value(g) for g in (0.005, 0.01, 0.02, 0.05)))
ESTIMATE = "robotics.fleets.assign.assign_tasks:estimate"
ak.declare(ESTIMATE, "param", tuple(ak.Value(k) for k in (0, 8, 16)))
VERIFY = "robotics.fleets.assign.assign_tasks:verify"
ak.declare(VERIFY, "param", tuple(ak.Value(r) for r in (1, 2, 4)))
#: The verified exact assignment as a config: the bounds' optimum, then verification rounds
#: without end; they stop once no chosen pair is at its bound, which proves the optimum (every
#: other pair's cost is a lower bound). Exact, and faster than the lazy method on small fleets
#: with long paths (benchmarks/lazy_assignment.py); the fleet benchmarks time it as a peer.
VERIFIED = ak.Config({ESTIMATE: "value:0", VERIFY: f"value:{10**9}"})
CANDIDATES = "robotics.fleets.assign.assign_tasks:candidates"
ak.declare(CANDIDATES, "param", tuple(ak.Value(k) for k in (32, 48, 64)))


class Assignment(Mapping[int, int]):
    """Robot index -> goal index, with the costs behind it and what could not be assigned.

    - ``costs``: the costs the solve worked on, robots x goals. From `solve` the dense matrix
      it was given (`cost_matrix`: exact, inf where unreachable; estimates under a config);
      from `assign_tasks` a sparse matrix (scipy ``csr_matrix``) of just the exact costs its
      searches found: a pair not stored there was never costed (not "cost 0");
    - ``cost``: the total cost of the assigned pairs (by ``costs``; under ``:estimate`` the
      cost model's), ``pair_costs`` each robot's;
    - ``bounded``: the robots whose pair's cost in ``cost`` is a lower bound, not its exact
      cost (only under ``:estimate``: the solve chose a pair no search costed);
    - ``unreachable``: every (robot, goal) pair with no path;
    - ``unassigned``: robots that got no goal (more robots than goals, or none reachable);
    - ``paths``: a `robotics.planning.astar.PathBatch` whose query i is robot i: its exact
      tuned A* path (`astar_batch` with ``ties="last"``, as planning breaks them, and the
      assignment's move model) from its start to its goal where its pair's exact cost came
      from such a search (``found[i]``): the verification rounds of ``:verify`` (`VERIFIED`).
      `robotics.plan_tasks` does not plan these robots again. None from the other methods
      (the lazy method's searches are many-target Dijkstra searches and keep no paths).
    """

    def __init__(self, pairs: dict[int, int], pair_costs: Mapping[int, float], *, robots: int,
                 unreachable: list[tuple[int, int]], costs: np.ndarray | csr_matrix,
                 bounded: Sequence[int] = (), paths: PathBatch | None = None) -> None:
        self._pairs = dict(sorted(pairs.items()))
        self.costs = costs
        self.pair_costs = {i: float(pair_costs[i]) for i in self._pairs}
        self.cost = float(sum(self.pair_costs.values()))
        self.bounded: list[int] = sorted(bounded)
        self.unreachable = unreachable
        self.unassigned: list[int] = [i for i in range(robots) if i not in self._pairs]
        self.paths = paths

    @classmethod
    def from_matrix(cls, pairs: dict[int, int], costs: np.ndarray) -> Assignment:
        """The assignment ``pairs`` on the dense ``costs`` matrix."""
        unreachable = [(int(i), int(j)) for i, j in np.argwhere(np.isinf(costs))]
        return cls(pairs, {i: float(costs[i, j]) for i, j in pairs.items()},
                   robots=costs.shape[0], unreachable=unreachable, costs=costs)

    def __getitem__(self, robot: int) -> int:
        return self._pairs[robot]

    def __iter__(self) -> Iterator[int]:
        return iter(self._pairs)

    def __len__(self) -> int:
        return len(self._pairs)

    def __repr__(self) -> str:
        return (f"Assignment({self._pairs}, cost={self.cost}, unassigned={self.unassigned}, "
                f"unreachable={len(self.unreachable)} pairs, bounded={len(self.bounded)})")


def cost_matrix(grid: GridMap, starts: Sequence[Cell] | np.ndarray,
                goals: Sequence[Cell] | np.ndarray, *, diagonal: bool = False) -> np.ndarray:
    """Exact path costs, robots x goals (inf where unreachable): one whole-map search per
    goal, all in one compiled call (`field_matrix`)."""
    rows, cols = grid.check_cells(starts, "start"), grid.check_cells(goals, "goal")
    if not len(rows) or not len(cols):
        return np.full((len(rows), len(cols)), np.inf)
    return field_matrix(grid, _indices(grid, cols), _indices(grid, rows), diagonal=diagonal)


def _indices(grid: GridMap, cells: Sequence[Cell] | np.ndarray) -> np.ndarray:
    """`GridMap.padded_free` indices of valid cells."""
    at = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    return (at[:, 0] + 1) * (grid.cols + 2) + at[:, 1] + 1


def solve(costs: np.ndarray) -> Assignment:
    """The assignment of least total cost for a robots x goals ``costs`` matrix (inf where a
    robot cannot reach a goal), by the Hungarian method on the whole matrix.

    Rectangular problems are fine: with more robots than goals some stay unassigned, with
    more goals some stay unused. Unreachable pairs are never assigned: the assignment first
    maximises the number of robots that get a reachable goal, then minimises the total cost.
    Deterministic (scipy's solver is).
    """
    finite = np.isfinite(costs)
    if not finite.any():
        return Assignment.from_matrix({}, costs)
    # a penalty above any feasible total makes the solver prefer one more reachable pair
    penalty = float(costs[finite].sum()) + 1.0
    robots, chosen = linear_sum_assignment(np.where(finite, costs, penalty))
    pairs = {int(i): int(j) for i, j in zip(robots, chosen, strict=True) if finite[i, j]}
    return Assignment.from_matrix(pairs, costs)


def assign(grid: GridMap, starts: Sequence[Cell], goals: Sequence[Cell], *,
           diagonal: bool = False) -> Assignment:
    """Assign robots (at ``starts``) to ``goals``, one goal each, minimising total path cost
    (`assign_tasks`: exactly optimal unless a config puts ``:gap`` or ``:estimate`` in force). Raises
    `InvalidCellError` for a start or goal off the map or blocked, `TaskError` for two robots
    on one cell.
    """
    check_distinct("robots", starts)
    return assign_tasks(grid, starts, goals, diagonal=diagonal)


#: ``stage(name)`` measures the code run inside it as the pipeline stage ``name``
StageTimer = Callable[[str], AbstractContextManager[object]]


def assign_tasks(grid: GridMap, starts: Sequence[Cell] | np.ndarray,
                 goals: Sequence[Cell] | np.ndarray, *, diagonal: bool = False,
                 stage: StageTimer | None = None) -> Assignment:
    """The least-total-cost assignment, lazily: exact costs only where the optimum needs them.

    Per component of the map (a robot reaches exactly the goals of its own component), the
    smaller side's cells ("rows") are assigned to the other side's ("columns"). The method
    works on a cost model C that is exact on the pairs searched so far and a lower bound on
    every other pair (the largest of the Manhattan / octile distance, the floors the
    searches leave and the map's landmark bounds, `map_landmarks`):

    1. every row and every column gets the exact costs of its `NEAR` nearest pairs from
       searches that stop there (`sparse_costs`); every pair a search did not settle costs
       at least its frontier (a floor);
    2. the optimum of C by column generation: the least-cost matching on a sparse set of
       pairs (scipy's `min_weight_full_bipartite_matching`; rows it cannot match search
       twice as far), its LP duals (`_duals`), and every pair outside the set whose bound
       undercuts the duals (`pairs_below`) joins the set, until none does: then the duals
       are feasible for every pair, so the matching is optimal on C (LP duality);
    3. the chosen pairs that C only bounds get exact costs (a search from each such row that
       stops once its pair is settled, costing every nearer pair too); back to 2, until
       every chosen pair is exact. C is below the true costs everywhere and exact on the
       matching, so the matching is optimal on the true costs: its total equals the dense
       Hungarian method's on `cost_matrix`.

    The searches are timed as ``stage("cost matrix")``, the rest as ``stage("assignment
    solve")``. Under ``:gap`` / ``:estimate`` (`GAP`, `ESTIMATE`, approximate; see the
    module docstring) it stops early. Unreachable pairs are reported, never assigned; with more robots than goals in a component some
    robots stay unassigned. Raises `InvalidCellError` for a bad cell.
    """
    rows, cols = grid.check_cells(starts, "start"), grid.check_cells(goals, "goal")
    timer: StageTimer = stage if stage is not None else (lambda name: nullcontext())
    knob = ak.active(ESTIMATE)
    near = _near(knob.x) if isinstance(knob, ak.Value) else None
    estimate = near is not None
    knob = ak.active(CANDIDATES)
    candidates = _candidates(knob.x) if isinstance(knob, ak.Value) else None
    if candidates is not None and near is None:
        near = 0  # without ``:estimate`` the candidates cost their bounds: no searches
    # a site is recorded as run only where it applies: ``:gap`` is the exact solver's stopping
    # rule (consulted only there: the cost model's solves never prove a gap), ``:verify``
    # checks the cost model's chosen pairs (the exact method verifies every one anyway; it is
    # looked up in the exact run too, which a study's hotspots read as "the site is there")
    gap: float | None = None
    if near is None:
        knob = ak.active(GAP)
        gap = _gap(knob.x) if isinstance(knob, ak.Value) else None
    knob = ak.active(VERIFY)
    rounds = (_rounds(knob.x) if isinstance(knob, ak.Value) and near is not None
              else None)
    with timer("cost matrix"):
        labels = component_labels(grid)
        robot_part, goal_part = labels[rows[:, 0], rows[:, 1]], labels[cols[:, 0], cols[:, 1]]
    chosen: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    paths: list[tuple[PathBatch, np.ndarray, np.ndarray]] = []
    found: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for part in np.intersect1d(robot_part, goal_part):
        robots, tasks = np.flatnonzero(robot_part == part), np.flatnonzero(goal_part == part)
        swap = robots.size > tasks.size
        a, b = (tasks, robots) if swap else (robots, tasks)
        lazy = _Lazy(grid, (cols if swap else rows)[a], (rows if swap else cols)[b], diagonal,
                     timer, NEAR if near is None else near, candidates,
                     verified=estimate and bool(rounds))
        match, match_cost, exact = lazy.run(gap, estimate=near is not None, rounds=rounds or 0)
        chosen.append((b[match], a, match_cost, exact) if swap else (a, b[match], match_cost,
                                                                      exact))
        if not swap and lazy.searched:  # a swapped component's searches ran from the goals
            with timer("cost matrix"):
                batch, verified = lazy.paths(match)
                paths.append((batch, np.arange(verified.size), a[verified]))
        i, j = lazy.keys // b.size, lazy.keys % b.size
        found.append((b[j], a[i], lazy.cost) if swap else (a[i], b[j], lazy.cost))
    if gap is not None:
        ak.record(GAP, executed=1, skipped=0)
    if estimate:
        ak.record(ESTIMATE, executed=1, skipped=0)
    if rounds is not None:
        ak.record(VERIFY, executed=1, skipped=0)
    if candidates is not None:
        ak.record(CANDIDATES, executed=1, skipped=0)
    with timer("assignment solve"):
        n, m = len(rows), len(cols)
        robot, goal, pair_cost, known = ((np.concatenate(x) for x in zip(*chosen, strict=True))
                                         if chosen else (np.zeros(0, dtype=np.int64),) * 4)
        ri, gj, cost = (np.concatenate(x) for x in zip(*found, strict=True)) if found else (
            np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0))
        known_costs = (csr_matrix((cost, (ri, gj)), shape=(n, m)) if ri.size
                       else csr_matrix((n, m)))  # none (bounds only): ~2x cheaper to make
        single = np.unique(np.concatenate([robot_part, goal_part])).size <= 1
        unreachable = [] if single else [
            (int(i), int(j)) for i, j in np.argwhere(robot_part[:, None] != goal_part[None, :])]
        assigned = robot.tolist()
        return Assignment(dict(zip(assigned, goal.tolist(), strict=True)),
                          dict(zip(assigned, pair_cost.tolist(), strict=True)), robots=n,
                          unreachable=unreachable,
                          costs=known_costs,
                          bounded=robot[~known.astype(bool)].tolist(),
                          paths=PathBatch.combined(n, paths) if paths else None)


def _near(x: float) -> int:
    return _integer(x, 0, "estimate {!r} nearest pairs costed exactly",
                    " (0: no searches, bounds only)")


def _candidates(x: float) -> int:
    return _integer(x, 1, "candidates {!r} nearest goals per robot")


def _rounds(x: float) -> int:
    return _integer(x, 1, "verify {!r} rounds of verifying the chosen pairs")


def _integer(x: float, least: int, what: str, note: str = "") -> int:
    """A site's level ``x`` as an integer of at least ``least``, else `OptionError` saying
    ``what`` (``{!r}``: the level) is not allowed."""
    if not (float(x).is_integer() and x >= least):
        raise OptionError(f"{what.format(x)} is not allowed; allowed: an integer >= {least}{note}")
    return int(x)


def _gap(x: float) -> float:
    if not (isinstance(x, (int, float)) and 0 <= x < 1):
        raise OptionError(f"gap {x!r} to the optimum is not allowed; allowed: a fraction "
                          "0 <= gap < 1 (0.01: within 1 %)")
    return float(x)


class _Lazy:
    """One component's lazy assignment (see `assign_tasks`): ``rows`` (cells, the smaller
    side) to ``cols``. A pair is a key ``i * len(cols) + j``; ``keys`` / ``cost`` (sorted,
    unique) are the exact costs found so far, ``bound_keys`` / ``bound_cost`` the pairs the
    column generation added with their lower bound; ``counts[i]`` how many nearest columns
    row i's search settled at least. With ``near`` 0 nothing is searched: the pairs start
    as each row's and column's `BOUNDED` nearest (by Manhattan / Chebyshev distance) at
    their bounds from the map's landmarks (`map_landmarks`), and rows the solve cannot match
    get bounded pairs to free columns instead of searches. ``verified``: verification rounds
    will solve again (`DENSE_VERIFIED`)."""

    def __init__(self, grid: GridMap, rows: np.ndarray, cols: np.ndarray, diagonal: bool,
                 stage: StageTimer, near: int = NEAR, candidates: int | None = None, *,
                 verified: bool = False) -> None:
        self.grid, self.rows, self.cols, self.diagonal, self.stage = (grid, rows, cols,
                                                                      diagonal, stage)
        self.n, self.m = len(rows), len(cols)
        self.rows_at, self.cols_at = _indices(grid, rows), _indices(grid, cols)
        self.keys, self.cost = np.zeros(0, dtype=np.int64), np.zeros(0)
        self.bound_keys, self.bound_cost = np.zeros(0, dtype=np.int64), np.zeros(0)
        self.row_floor, self.col_floor = np.zeros(self.n), np.zeros(self.m)
        self.counts = np.full(self.n, min(near, self.m), dtype=np.int64)
        self.u, self.v = np.zeros(self.n), np.zeros(self.m)
        self.priced = np.full(self.n, -np.inf)  # u of each row when its pairs were last priced
        self.col_of_row = np.full(self.n, -1, dtype=np.int64)
        self.row_of_col = np.full(self.m, -1, dtype=np.int64)
        self.searches = near > 0
        self.candidates = candidates
        self.dense: np.ndarray | None = None  # every pair's bound, where small enough
        self.searched: list[tuple[np.ndarray, PathBatch]] = []  # `_verify`'s pairs and paths
        # the candidates (CSR by row, `nearest_pairs`): each row's start, indices by bound
        self.indptr = self.by_bound = np.zeros(0, dtype=np.int64)
        with stage("cost matrix"):
            self._landmarks()
            whole = (DENSE_CANDIDATES if candidates is not None else
                     min(DENSE_PAIRS, DENSE_VERIFIED) if verified else DENSE_PAIRS)
            if candidates is not None and (self.searches or self.n * self.m > whole):
                if self.searches:
                    self._search_rows(np.arange(self.n), counts=self.counts)
                self._candidate_pairs(candidates)
                return
            self.candidates = None
            if not self.searches and self.n * self.m <= whole:
                self.dense = bound_matrix(rows, cols, at_sources=self.at_rows,
                                          at_targets=self.at_cols, diagonal=diagonal)
                return
            if not self.searches:
                self._bound_nearest()
                return
            self._search_rows(np.arange(self.n), counts=self.counts)
            s, t, c, self.col_floor = sparse_costs(grid, self.cols_at, self.rows_at,
                                                   counts=np.full(self.m, min(near, self.n)),
                                                   diagonal=diagonal)
            self.keys, self.cost = _merged(self.keys, self.cost, t * self.m + s, c)

    def run(self, gap: float | None, *, estimate: bool = False,
            rounds: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The matching (row -> column), its pairs' exact costs and which of them are exact
        (all): optimal when ``gap`` is None, else within ``gap`` (relative) of the optimum.
        With ``estimate`` the optimum of the cost model as it stands after step 2, with the
        model's costs (bounds where no search reached the pair, there ``False``), after
        ``rounds`` rounds of giving the chosen bounded pairs their exact costs (`_verify`)
        and solving again."""
        while True:
            match, match_cost = self._optimum()
            with self.stage("assignment solve"):
                chosen = np.arange(self.n) * self.m + match
                exact = _members(chosen, self.keys)
                bounded = np.flatnonzero(~exact)
            if bounded.size == 0 or (estimate and rounds == 0):
                return match, match_cost, exact
            if estimate:
                rounds -= 1
                self._verify(bounded, match[bounded])
                continue
            with self.stage("cost matrix"):
                self._search_rows(bounded, listed=self._reach(bounded, match_cost[bounded]))
            if gap is not None:
                with self.stage("assignment solve"):
                    exact = self.cost[np.searchsorted(self.keys, chosen)]
                # the optimum on the bounds is a lower bound on the true optimum
                if exact.sum() <= (1.0 + gap) * match_cost.sum():
                    return match, exact, np.ones(self.n, dtype=bool)

    def _verify(self, rows: np.ndarray, cols: np.ndarray) -> None:
        """The exact costs of the pairs (``rows``, ``cols``) from one exact A* search each
        (`astar_batch`), into the cost model (and the dense bounds, where the solve uses
        them)."""
        with self.stage("cost matrix"):
            paths = astar_batch(self.grid, self.rows[rows], self.cols[cols],
                                diagonal=self.diagonal, ties="last")  # as planning breaks them
            if not paths.found.all():
                raise AssertionError("a pair within one component has no path")
            cost = paths.costs()
            self.searched.append((rows * self.m + cols, paths))
            self.keys, self.cost = _merged(self.keys, self.cost, rows * self.m + cols, cost)
            if self.dense is not None:
                self.dense = self.dense.astype(np.float64, copy=False)
                self.dense[rows, cols] = cost

    def paths(self, match: np.ndarray) -> tuple[PathBatch, np.ndarray]:
        """The paths `_verify` found for pairs of ``match`` and their rows (a pair is verified
        once: then it is exact, never at its bound again)."""
        parts: list[tuple[PathBatch, np.ndarray, np.ndarray]] = []
        rows: list[np.ndarray] = []
        done = 0
        for keys, batch in self.searched:
            picked = np.flatnonzero(match[keys // self.m] == keys % self.m)
            parts.append((batch, picked, np.arange(done, done + picked.size)))
            rows.append(keys[picked] // self.m)
            done += picked.size
        chosen = np.concatenate(rows)
        return PathBatch.combined(chosen.size, parts), chosen

    def _reach(self, rows: np.ndarray, chosen: np.ndarray) -> list[np.ndarray]:
        """For each of ``rows``, the bounded pairs a search should settle: those whose
        bound is at most `REACH` times its chosen pair's (so a row the solve moves on to a
        farther pair finds it costed already)."""
        i, j = self.bound_keys // self.m, self.bound_keys % self.m
        start = np.searchsorted(i, rows)
        stop = np.searchsorted(i, rows, side="right")
        return [j[a:b][self.bound_cost[a:b] <= REACH * c]
                for a, b, c in zip(start, stop, chosen, strict=True)]

    def _optimum(self) -> tuple[np.ndarray, np.ndarray]:
        """The optimal matching on the cost model and its pairs' costs (step 2), from the
        duals and matching of the last call (only the rows whose pair changed are matched
        again). With every pair's bound at hand (`DENSE_PAIRS`), the Hungarian method on
        them all."""
        if self.dense is not None:
            with self.stage("assignment solve"):
                _, match = linear_sum_assignment(self.dense)
                return match, self.dense[np.arange(self.n), match]
        if self.candidates is not None:
            with self.stage("assignment solve"):
                keys, cost = (_merged(self.keys, self.cost, self.bound_keys, self.bound_cost)
                              if self.keys.size else (self.bound_keys, self.bound_cost))
                # each row's pairs by cost, least first (the auction's bids stop early on it)
                if self.keys.size:
                    row = keys // self.m
                    indptr, order = (np.searchsorted(row, np.arange(self.n + 1)),
                                     np.lexsort((cost, row)))
                else:
                    indptr, order = self.indptr, self.by_bound
                start = START
                if self.n < self.m:
                    # one phase from v = 0: a goal left free keeps v = 0 (the guarantee)
                    self.v[:], self.row_of_col[:], self.col_of_row[:], start = 0.0, -1, -1, EPS
                kernels.auction(indptr, keys[order] % self.m, cost[order], self.v,
                                self.row_of_col, self.col_of_row, EPS, start, SCALE)
                match = self.col_of_row.copy()
                return match, cost[np.searchsorted(keys, np.arange(self.n) * self.m + match)]
        while True:
            with self.stage("assignment solve"):
                keys, cost = _merged(self.keys, self.cost, self.bound_keys, self.bound_cost)
                short = self._match(keys, cost)
            if short.size:
                with self.stage("cost matrix"):
                    self._widen(short)
                continue
            with self.stage("assignment solve"):
                match = self.col_of_row.copy()
                match_cost = cost[np.searchsorted(keys, np.arange(self.n) * self.m + match)]
                i, j, bound = self._below(keys)
            if i.size == 0:
                return match, match_cost
            self.bound_keys, self.bound_cost = _merged(self.bound_keys, self.bound_cost,
                                                       i * self.m + j, bound)

    def _match(self, keys: np.ndarray, cost: np.ndarray) -> np.ndarray:
        """Match every row on the pairs ``keys`` / ``cost`` (`robotics.fleets.assign_kernels`),
        keeping the duals; returns the rows of the sets that cannot be matched on these pairs
        (Hall's condition fails: they must search further), else an empty array."""
        indptr = np.searchsorted(keys // self.m, np.arange(self.n + 1))
        cols = keys % self.m
        args = (indptr, cols, cost, self.u, self.v, self.row_of_col, self.col_of_row)
        if kernels.refit(*args, TOL) and self.n < self.m:
            # a freed column with v != 0 would break the rectangular proof: start afresh
            self.v[:], self.row_of_col[:], self.col_of_row[:] = 0.0, -1, -1
            self.priced[:] = -np.inf  # v rose: every row may have pairs below again
            kernels.refit(*args, TOL)
        if not self.searches:
            kernels.reduce_rows(*args, TOL)
        reached = np.zeros(self.n, dtype=bool)
        kernels.augment_free(*args, reached)
        return np.flatnonzero(reached)

    def _search_rows(self, which: np.ndarray, *, counts: np.ndarray | None = None,
                     listed: list[np.ndarray] | None = None) -> None:
        """Exact costs from the searches of rows ``which`` (see `sparse_costs`)."""
        s, t, c, floor = sparse_costs(self.grid, self.rows_at[which], self.cols_at,
                                      counts=counts, listed=listed, diagonal=self.diagonal)
        self.keys, self.cost = _merged(self.keys, self.cost, which[s] * self.m + t, c)
        self.row_floor[which] = np.maximum(self.row_floor[which], floor)

    def _bound_nearest(self) -> None:
        """No searches (``near`` 0): every row's and column's `BOUNDED` nearest pairs at
        their bounds."""
        norm = np.inf if self.diagonal else 1
        _, j = cKDTree(self.cols).query(self.rows, k=min(BOUNDED, self.m), p=norm)
        _, i = cKDTree(self.rows).query(self.cols, k=min(BOUNDED, self.n), p=norm)
        j, i = j.reshape(self.n, -1), i.reshape(self.m, -1)
        rows = np.concatenate([np.repeat(np.arange(self.n), j.shape[1]), i.ravel()])
        cols = np.concatenate([j.ravel(), np.repeat(np.arange(self.m), i.shape[1])])
        self._add_bounds(rows, cols)

    def _candidate_pairs(self, k: int) -> None:
        """Each row's ``k`` nearest columns by bound (`nearest_pairs`) and its pair in
        `_curve_matching` (so that every row can be matched), at their bounds."""
        curve_rows, curve_cols = _curve_matching(self.rows, self.cols)
        extra = np.empty(self.n, dtype=np.int64)
        extra[curve_rows] = curve_cols
        self.indptr, j, self.bound_cost, self.by_bound = nearest_pairs(
            self.rows, self.cols, k, at_sources=self.at_rows, at_targets=self.at_cols,
            extra=extra, diagonal=self.diagonal)
        self.bound_keys = np.repeat(np.arange(self.n), np.diff(self.indptr)) * self.m + j

    def _add_bounds(self, i: np.ndarray, j: np.ndarray) -> None:
        """Pairs (``i``, ``j``) join the solve's set at their lower bounds (`pair_bounds`)."""
        bound = pair_bounds(self.rows, self.cols, i, j, at_sources=self.at_rows,
                            at_targets=self.at_cols, diagonal=self.diagonal)
        self.bound_keys, self.bound_cost = _merged(self.bound_keys, self.bound_cost,
                                                   i * self.m + j, bound)

    def _widen(self, short: np.ndarray) -> None:
        """Rows ``short`` cannot all be matched on the pairs so far (Hall's condition
        fails): each searches on, to twice its nearest columns. Without searches the rows
        left free get their `WIDE` nearest free columns at their bounds instead."""
        if not self.searches:
            short = short[self.col_of_row[short] < 0]
            free = np.flatnonzero(self.row_of_col < 0)
            _, j = cKDTree(self.cols[free]).query(self.rows[short], k=min(WIDE, free.size),
                                                  p=np.inf if self.diagonal else 1)
            self._add_bounds(np.repeat(short, j.size // short.size), free[j.ravel()])
            return
        if np.all(self.counts[short] >= self.m):
            raise AssertionError("rows reaching every column have no matching")
        self.counts[short] = np.minimum(2 * self.counts[short], self.m)
        self._search_rows(short, counts=self.counts[short])

    def _below(self, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The pairs outside ``keys`` whose lower bound is below u_i + v_j, each row's
        `PRICED` most below (partial pricing), and their bounds. Only rows whose u grew
        since they were last looked at in full can have new ones: v only falls, and bounds
        and costs only rise."""
        rows = np.flatnonzero(self.u > self.priced + TOL)
        start = np.searchsorted(keys, rows * self.m)
        length = np.searchsorted(keys, (rows + 1) * self.m) - start
        ptr = np.concatenate([[0], np.cumsum(length)])
        known = keys[np.arange(ptr[-1]) + np.repeat(start - ptr[:-1], length)] % self.m
        i, j, bound, more = best_pairs_below(
            self.rows[rows], self.cols, self.u[rows], self.v, best=PRICED,
            floor_sources=self.row_floor[rows], floor_targets=self.col_floor,
            at_sources=self.at_rows[rows], at_targets=self.at_cols, leave_out=(ptr, known),
            diagonal=self.diagonal, tol=TOL)
        self.priced[rows] = self.u[rows]
        self.priced[rows[more]] = -np.inf  # pairs left out: look at these rows again
        return rows[i], j, bound

    def _landmarks(self) -> None:
        """The map's landmark fields (`map_landmarks`, searched once per map) at the rows and
        columns: landmark (ALT) bounds for `_below`, a look-up, no search per fleet."""
        fields = map_landmarks(self.grid, diagonal=self.diagonal)
        at_rows, at_cols = fields[self.rows_at], fields[self.cols_at]
        reach = np.isfinite(at_rows[0])  # the landmarks of this component
        if not reach.all():  # (a map of one component: every landmark, no second copy)
            at_rows, at_cols = at_rows[:, reach], at_cols[:, reach]
        self.at_rows = np.ascontiguousarray(at_rows, dtype=np.float64)
        self.at_cols = np.ascontiguousarray(at_cols, dtype=np.float64)


def _curve_matching(rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A matching of every row (cells; no more rows than columns) to a distinct column, of
    near pairs: rows and columns in Z-order (Morton) along the map, the r-th of n rows to
    the column at rank r * m // n. With its pairs in the set every row can be matched."""
    def rank(cells: np.ndarray) -> np.ndarray:
        key = (_spread(cells[:, 0]) << 1) | _spread(cells[:, 1])
        return np.argsort(key, kind="stable")

    n, m = len(rows), len(cols)
    return rank(rows), rank(cols)[np.arange(n) * m // n]


def _spread(x: np.ndarray) -> np.ndarray:
    """The bits of ``x`` (non-negative, below 2**31) spread apart, bit b to bit 2b (Morton
    interleaving by shifts and masks)."""
    x = x.astype(np.int64)
    for shift, mask in ((16, 0x0000FFFF0000FFFF), (8, 0x00FF00FF00FF00FF),
                        (4, 0x0F0F0F0F0F0F0F0F), (2, 0x3333333333333333),
                        (1, 0x5555555555555555)):
        x = (x | (x << shift)) & mask
    return x


def _merged(keys: np.ndarray, cost: np.ndarray, more: np.ndarray,
            more_cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs ``keys`` (sorted, unique) and ``more``, sorted and unique; where a pair is in
    both, its cost from ``keys``. Linear in ``keys`` (``more`` is sorted alone)."""
    more, first = np.unique(more, return_index=True)
    new = ~_members(more, keys)
    at = np.searchsorted(keys, more[new])
    return np.insert(keys, at, more[new]), np.insert(cost, at, more_cost[first][new])


def _members(keys: np.ndarray, sorted_keys: np.ndarray) -> np.ndarray:
    """Which of ``keys`` are in ``sorted_keys``."""
    if sorted_keys.size == 0:
        return np.zeros(keys.size, dtype=bool)
    at = np.minimum(np.searchsorted(sorted_keys, keys), sorted_keys.size - 1)
    return sorted_keys[at] == keys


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
