"""Assignment: optimal against brute force over permutations, rectangular, unreachable pairs."""

import itertools
import math
from collections import Counter
from unittest import mock

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.optimize import linear_sum_assignment

import approxkit as ak
from robotics import GridMap, InvalidCellError, OptionError, assign, cost_matrix, maps
from robotics.fleets import assign as lazy
from robotics.fleets import assign_kernels
from robotics.fleets.assign import (
    CANDIDATES,
    ESTIMATE,
    GAP,
    VERIFIED,
    VERIFY,
    assign_tasks,
    solve,
)
from robotics.fleets.tasks import PLANNING_TIES
from robotics.planning.astar import astar_batch
from robotics.planning.fields import component_labels, map_landmarks
from tests.robotics.test_astar import reference_distances


@st.composite
def problems(draw):
    rows, cols = draw(st.integers(2, 10)), draw(st.integers(2, 10))
    density = draw(st.sampled_from([0.0, 0.2, 0.4]))
    noise = draw(hnp.arrays(np.float64, (rows, cols), elements=st.floats(0, 1)))
    blocked = noise < density
    free = [tuple(map(int, c)) for c in np.argwhere(~blocked)]
    if not free:
        blocked[0, 0] = False
        free = [(0, 0)]
    cell = st.sampled_from(free)
    starts = draw(st.lists(cell, min_size=0, max_size=4, unique=True))  # robots on distinct cells
    goals = draw(st.lists(cell, min_size=0, max_size=4))
    return GridMap(blocked), starts, goals, draw(st.booleans())


def brute_force(costs: np.ndarray) -> tuple[int, float]:
    """(most reachable pairs, least total cost among those) over every injective assignment."""
    n_robots, n_goals = costs.shape
    best = (0, 0.0)
    for k in range(min(n_robots, n_goals), 0, -1):
        for robots in itertools.combinations(range(n_robots), k):
            for goals in itertools.permutations(range(n_goals), k):
                total = sum(costs[r, g] for r, g in zip(robots, goals, strict=True))
                if math.isfinite(total) and (k > best[0] or total < best[1]):
                    best = (k, total)
        if best[0] == k:
            return best
    return best


@given(problems())
def test_assignment_is_optimal_against_brute_force(problem):
    grid, starts, goals, diagonal = problem
    result = assign(grid, starts, goals, diagonal=diagonal)
    reference = np.array([[reference_distances(grid.blocked, s, diagonal)[g] for g in goals]
                          for s in starts]).reshape(len(starts), len(goals))
    dense = cost_matrix(grid, starts, goals, diagonal=diagonal)
    assert np.array_equal(np.isinf(dense), np.isinf(reference))
    assert np.allclose(dense[np.isfinite(reference)], reference[np.isfinite(reference)])
    stored = result.costs.tocoo()  # the exact costs the lazy method computed
    assert np.allclose(stored.data, reference[stored.row, stored.col])
    n_best, cost_best = brute_force(reference)
    assert len(result) == n_best
    assert result.cost == pytest.approx(cost_best, abs=1e-9)
    assert len(set(result.values())) == len(result)  # each goal at most once
    assert all(math.isfinite(reference[r, g]) for r, g in result.items())
    assert set(result.unassigned) == set(range(len(starts))) - set(result)
    assert result.unreachable == [(int(r), int(g)) for r, g in np.argwhere(np.isinf(reference))]
    again = assign(grid, starts, goals, diagonal=diagonal)
    assert dict(again) == dict(result)


def test_rectangular_problems_leave_robots_or_goals_over():
    grid = maps.warehouse()
    starts = [(0, 0), (21, 23), (4, 5)]
    more_robots = assign(grid, starts, [(0, 1)])
    assert dict(more_robots) == {0: 0} and more_robots.unassigned == [1, 2]
    more_goals = assign(grid, starts[:1], [(21, 23), (0, 2), (5, 5)])
    assert dict(more_goals) == {0: 1} and more_goals.cost == 2


def test_unreachable_pairs_are_reported_and_never_assigned():
    grid = GridMap.from_ascii("""
        ..#..
        ..#..
    """)
    result = assign(grid, [(0, 0), (0, 4)], [(1, 0), (1, 1)])
    assert dict(result) == {0: 1} or dict(result) == {0: 0}
    assert result.unassigned == [1]
    assert result.unreachable == [(1, 0), (1, 1)]
    nothing = assign(grid, [(0, 0)], [(0, 4)])
    assert dict(nothing) == {} and nothing.unassigned == [0] and nothing.cost == 0


def test_bad_cells_name_the_robot_or_goal():
    grid = GridMap.from_ascii(".#\n..")
    with pytest.raises(InvalidCellError, match=r"start 1 \(0, 1\) is blocked"):
        assign(grid, [(0, 0), (0, 1)], [(1, 1)])
    with pytest.raises(InvalidCellError, match=r"goal 0 \(5, 5\) is off the map"):
        assign(grid, [(0, 0)], [(5, 5)])


def test_two_robots_on_one_start_are_refused_naming_both_and_the_cell() -> None:
    from robotics.errors import TaskError

    grid = GridMap.from_ascii("....\n....\n....")
    with pytest.raises(TaskError, match=r"robots 0 and 2 are both at \(1, 1\)"):
        assign(grid, [(1, 1), (0, 0), (1, 1)], [(2, 3), (1, 3), (0, 3)])


@st.composite
def fleets_on_warehouses(draw):
    """A cluttered warehouse (several components at times) and robots and goals on free
    cells, as many or fewer or more of either."""
    grid = maps.random_warehouse(draw(st.integers(12, 40)), draw(st.integers(12, 40)),
                                 seed=draw(st.integers(0, 50)),
                                 clutter=draw(st.sampled_from([0.0, 0.1, 0.3])))
    free = grid.free_cells()
    n, m = draw(st.integers(1, 40)), draw(st.integers(1, 40))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    cells = [free[i] for i in rng.choice(len(free), min(n + m, len(free)), replace=False)]
    return grid, cells[:n], cells[n:] or cells[:1], draw(st.booleans())


@settings(max_examples=120, deadline=None)
@given(fleets_on_warehouses(), st.sampled_from([1, 2, 8]), st.sampled_from([1, 4]),
       st.sampled_from([1.0, 2.0]))
def test_the_lazy_method_finds_the_dense_hungarian_optimum(problem, near, priced, reach) -> None:
    grid, starts, goals, diagonal = problem
    dense = solve(cost_matrix(grid, starts, goals, diagonal=diagonal))
    with mock.patch.multiple(lazy, NEAR=near, PRICED=priced, REACH=reach):
        result = assign_tasks(grid, starts, goals, diagonal=diagonal)
    exact = cost_matrix(grid, starts, goals, diagonal=diagonal)
    assert len(result) == len(dense)  # as many robots served
    assert result.cost == pytest.approx(dense.cost, abs=1e-9)
    assert result.cost == pytest.approx(sum(exact[i, j] for i, j in result.items()), abs=1e-9)
    assert len(set(result.values())) == len(result)
    assert len(result.unassigned) == len(dense.unassigned)
    assert sorted(result.unreachable) == sorted(dense.unreachable)


@settings(max_examples=40, deadline=None)
@given(fleets_on_warehouses(), st.sampled_from([0.0, 0.01, 0.05, 0.2]))
def test_under_a_gap_the_total_is_within_it_of_the_optimum(problem, gap) -> None:
    grid, starts, goals, diagonal = problem
    optimum = solve(cost_matrix(grid, starts, goals, diagonal=diagonal)).cost
    with ak.use(ak.Config({GAP: ak.Value(gap)})) as run:
        result = assign_tasks(grid, starts, goals, diagonal=diagonal)
    exact = cost_matrix(grid, starts, goals, diagonal=diagonal)
    true = sum(exact[i, j] for i, j in result.items())
    assert result.cost == pytest.approx(true, abs=1e-9)  # the costs it reports are exact
    assert optimum - 1e-9 <= true <= (1 + gap) * optimum + 1e-9
    assert run.stats[GAP].executed == 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_crowded_fleet_stops_only_within_the_gap(seed: int) -> None:
    grid = maps.random_warehouse(80, 80, seed=seed, clutter=0.1)
    free = grid.free_cells()
    cells = [free[i] for i in np.random.default_rng(seed).choice(len(free), 300, replace=False)]
    starts, goals = cells[:150], cells[150:]
    exact = cost_matrix(grid, starts, goals)
    optimum = solve(exact).cost
    for gap in (0.0, 0.002):
        with ak.use(ak.Config({GAP: ak.Value(gap)})):
            result = assign_tasks(grid, starts, goals)
        assert optimum <= sum(exact[i, j] for i, j in result.items()) <= (1 + gap) * optimum


@settings(max_examples=60, deadline=None)
@given(fleets_on_warehouses(), st.sampled_from([0, 1, 2, 8]))
def test_an_estimate_serves_as_many_robots_at_costs_that_bound_the_true_ones(problem, k) -> None:
    grid, starts, goals, diagonal = problem
    dense = solve(cost_matrix(grid, starts, goals, diagonal=diagonal))
    with ak.use(ak.Config({ESTIMATE: ak.Value(k)})) as run:
        result = assign_tasks(grid, starts, goals, diagonal=diagonal)
    exact = cost_matrix(grid, starts, goals, diagonal=diagonal)
    assert len(result) == len(dense) and len(set(result.values())) == len(result)
    assert all(np.isfinite(exact[i, j]) for i, j in result.items())  # valid pairs only
    for i, j in result.items():  # exact where it says so, a lower bound where it says bound
        if i in result.bounded:
            assert result.pair_costs[i] <= exact[i, j] + 1e-9
        else:
            assert result.pair_costs[i] == pytest.approx(exact[i, j], abs=1e-9)
    true = sum(exact[i, j] for i, j in result.items())
    assert result.cost <= true + 1e-9 and true >= dense.cost - 1e-9
    assert result.cost <= dense.cost + 1e-9  # the optimum of a model below the true costs
    assert run.stats[ESTIMATE].executed == 1


def bounds_reference(grid: GridMap, starts: list, goals: list, diagonal: bool) -> np.ndarray:
    """Every pair's lower bound, by numpy: the largest of the Manhattan (octile) distance and
    the map's landmark bounds of the landmarks in the pair's component (inf across
    components)."""
    fields = map_landmarks(grid, diagonal=diagonal)
    at = lambda cells: fields[(np.array(cells)[:, 0] + 1) * (grid.cols + 2)  # noqa: E731
                              + np.array(cells)[:, 1] + 1]
    a, b = at(starts).astype(float), at(goals).astype(float)
    both = np.isfinite(a)[:, None, :] & np.isfinite(b)[None, :, :]
    a, b = np.where(np.isfinite(a), a, 0.0), np.where(np.isfinite(b), b, 0.0)
    d = np.abs(np.array(starts)[:, None, :] - np.array(goals)[None, :, :])
    grid_d = (d.max(axis=2) + (math.sqrt(2) - 1) * d.min(axis=2)) if diagonal else d.sum(axis=2)
    gap = np.where(both, np.abs(a[:, None, :] - b[None, :, :]), 0.0)
    labels = component_labels(grid)
    same = (labels[tuple(np.array(starts).T)][:, None] ==
            labels[tuple(np.array(goals).T)][None, :])
    return np.where(same, np.maximum(grid_d, gap.max(axis=2, initial=0.0)), np.inf)


@settings(max_examples=80, deadline=None)
@given(fleets_on_warehouses(), st.sampled_from([0, 10**9]), st.sampled_from([1, 4]))
def test_the_bounds_only_estimate_is_the_optimum_of_every_pairs_bound(problem, dense,
                                                                      priced) -> None:
    """Whole (``DENSE_PAIRS`` above the problem) or by column generation (below it), the
    cheap end's assignment is the least-total-bound one over all pairs."""
    grid, starts, goals, diagonal = problem
    reference = solve(bounds_reference(grid, starts, goals, diagonal))
    with mock.patch.multiple(lazy, DENSE_PAIRS=dense, PRICED=priced), \
            ak.use(ak.Config({ESTIMATE: ak.Value(0)})):
        result = assign_tasks(grid, starts, goals, diagonal=diagonal)
    assert len(result) == len(reference) and len(set(result.values())) == len(result)
    assert result.cost == pytest.approx(reference.cost, abs=1e-6)
    bounds = bounds_reference(grid, starts, goals, diagonal)
    assert result.cost == pytest.approx(sum(bounds[i, j] for i, j in result.items()), abs=1e-6)


def test_the_bounds_only_estimate_searches_nothing_and_says_every_pair_is_a_bound() -> None:
    grid = maps.random_warehouse(60, 60, seed=4)
    free = grid.free_cells()
    cells = [free[i] for i in np.random.default_rng(4).choice(len(free), 120, replace=False)]
    with ak.use(ak.Config({ESTIMATE: ak.Value(0)})):
        assign_tasks(grid, cells[:60], cells[60:])  # the map's landmark fields, once
        with mock.patch.multiple(lazy, sparse_costs=mock.DEFAULT, field_matrix=mock.DEFAULT) as m:
            result = assign_tasks(grid, cells[:60], cells[60:])
    assert not m["sparse_costs"].called and not m["field_matrix"].called
    assert len(result) == 60 and result.costs.nnz == 0 and result.bounded == list(range(60))


def test_the_bounds_only_estimate_beats_manhattan_with_the_maps_landmarks() -> None:
    """The landmark bounds lift the model above the Manhattan distances' optimum, and its
    assignment is nearer the true optimum than the Manhattan one."""
    above = nearer = 0
    for seed in range(3):
        grid = maps.random_warehouse(80, 80, seed=seed)
        free = grid.free_cells()
        cells = [free[i] for i in np.random.default_rng(seed).choice(len(free), 200,
                                                                      replace=False)]
        starts, goals = np.array(cells[:100]), np.array(cells[100:])
        manhattan = solve(np.abs(starts[:, None] - goals[None]).sum(axis=2).astype(float))
        exact = cost_matrix(grid, cells[:100], cells[100:])
        with ak.use(ak.Config({ESTIMATE: ak.Value(0)})):
            result = assign_tasks(grid, cells[:100], cells[100:])
        above += result.cost > manhattan.cost + 1e-9
        true = [sum(exact[i, j] for i, j in a.items()) for a in (result, manhattan)]
        nearer += true[0] < true[1]
    assert above == 3 and nearer >= 2


def test_an_estimate_keeps_bounds_where_the_exact_method_would_search() -> None:
    below = 0
    for seed in range(3):
        grid = maps.random_warehouse(80, 80, seed=seed, clutter=0.1)
        free = grid.free_cells()
        cells = [free[i] for i in np.random.default_rng(seed).choice(len(free), 300,
                                                                      replace=False)]
        exact = cost_matrix(grid, cells[:150], cells[150:])
        with ak.use(ak.Config({ESTIMATE: ak.Value(2)})):
            result = assign_tasks(grid, cells[:150], cells[150:])
        below += result.cost < sum(exact[i, j] for i, j in result.items())
    assert below > 0


@settings(max_examples=80, deadline=None)
@given(fleets_on_warehouses(), st.sampled_from([0, 2]), st.sampled_from([0, 10**9]),
       st.sampled_from([1, 2]))
def test_verifying_the_chosen_pairs_makes_them_exact_and_converges_to_the_optimum(
        problem, k, dense, rounds) -> None:
    """Under ``:estimate`` (dense route and column generation), ``rounds`` rounds of
    ``:verify``: every pair not named ``bounded`` costs exactly its true cost, the others at
    most it, and the model's optimum is no lower than the estimate's alone (its costs only
    rose) nor above the true optimum; run to convergence, no pair is left at a bound and the
    total is the dense Hungarian optimum of the exact costs."""
    grid, starts, goals, diagonal = problem
    exact = cost_matrix(grid, starts, goals, diagonal=diagonal)
    optimum = solve(exact)
    with mock.patch.multiple(lazy, DENSE_PAIRS=dense):
        with ak.use(ak.Config({ESTIMATE: ak.Value(k)})):
            estimate = assign_tasks(grid, starts, goals, diagonal=diagonal)
        with ak.use(ak.Config({ESTIMATE: ak.Value(k), VERIFY: ak.Value(rounds)})) as run:
            result = assign_tasks(grid, starts, goals, diagonal=diagonal)
        with ak.use(VERIFIED if k == 0 else  # the public verified exact method
                    ak.Config({ESTIMATE: ak.Value(k), VERIFY: ak.Value(10**6)})):
            converged = assign_tasks(grid, starts, goals, diagonal=diagonal)
    assert run.stats[VERIFY].executed == 1
    assert len(result) == len(optimum) and len(set(result.values())) == len(result)
    for i, j in result.items():
        if i in result.bounded:
            assert result.pair_costs[i] <= exact[i, j] + 1e-9
        else:
            assert result.pair_costs[i] == pytest.approx(exact[i, j], abs=1e-9)
            assert result.costs[i, j] == pytest.approx(exact[i, j], abs=1e-9)
    assert estimate.cost - 1e-6 <= result.cost <= optimum.cost + 1e-6
    assert converged.bounded == [] and len(converged) == len(optimum)
    assert converged.cost == pytest.approx(optimum.cost, abs=1e-6)
    assert sum(exact[i, j] for i, j in converged.items()) == pytest.approx(optimum.cost,
                                                                           abs=1e-6)


@settings(max_examples=60, deadline=None)
@given(problems())
@example((GridMap.from_ascii("....."), [(0, 0), (0, 4)], [(0, 1)], False))  # more robots
def test_the_verified_assignment_keeps_each_robots_path_from_its_start_to_its_goal(problem):
    """Under `VERIFIED` every chosen pair was searched once (exact A*): ``paths`` has that
    path, exactly planning's from the robot's start to its goal (and its expansions), for every
    assigned robot whose component has no more robots than goals (elsewhere the searches ran
    from the goals), and no path for any other robot."""
    grid, starts, goals, diagonal = problem
    with ak.use(VERIFIED):
        result = assign_tasks(grid, starts, goals, diagonal=diagonal)
    labels = component_labels(grid)
    robots_in, goals_in = Counter(labels[s] for s in starts), Counter(labels[g] for g in goals)
    kept = {i for i in result if robots_in[labels[starts[i]]] <= goals_in[labels[starts[i]]]}
    paths = result.paths
    assert assign_tasks(grid, starts, goals, diagonal=diagonal).paths is None  # lazy: none
    if paths is None:  # no pair searched at all
        assert kept == set()
        return
    assert len(paths.found) == len(starts) and set(np.flatnonzero(paths.found).tolist()) == kept
    for i in kept:  # the search planning runs
        path = astar_batch(grid, [starts[i]], [goals[result[i]]], diagonal=diagonal,
                           ties=PLANNING_TIES)
        assert paths.cells[paths.offsets[i]:paths.offsets[i + 1]].tolist() == path.cells.tolist()
        assert paths.expansions[i] == path.expansions[0]


@settings(max_examples=100, deadline=None)
@given(fleets_on_warehouses(), st.sampled_from([1, 3, 10**3]), st.sampled_from([None, 0, 2]),
       st.sampled_from([0, 10**9]))
def test_the_candidates_solver_matches_on_the_cost_model_near_its_optimum(problem, k, near,
                                                                         dense) -> None:
    """Under ``:candidates`` (alone: the bounds; with ``:estimate``: its costs; by the auction
    or, below ``DENSE_CANDIDATES`` pairs, whole) every robot that can be served is, each pair
    costs its model cost (exact where not ``bounded``, else the bound), the total is no less
    than the optimum of every pair's bound, and where every pair is a candidate within n *
    EPS of it (the auction's guarantee; solved whole: equal to it)."""
    grid, starts, goals, diagonal = problem
    bounds = bounds_reference(grid, starts, goals, diagonal)
    exact = cost_matrix(grid, starts, goals, diagonal=diagonal)
    reference = solve(bounds)
    config = {CANDIDATES: ak.Value(k)} | ({} if near is None else {ESTIMATE: ak.Value(near)})
    with mock.patch.multiple(lazy, DENSE_CANDIDATES=dense), ak.use(ak.Config(config)) as run:
        result = assign_tasks(grid, starts, goals, diagonal=diagonal)
    assert run.stats[CANDIDATES].executed == 1
    assert (ESTIMATE in run.stats and run.stats[ESTIMATE].executed == 1) == (near is not None)
    assert len(result) == len(reference) and len(set(result.values())) == len(result)
    if not near:
        assert result.bounded == sorted(result)
    for i, j in result.items():
        if i in result.bounded:
            assert result.pair_costs[i] == pytest.approx(bounds[i, j], abs=1e-9)
        else:
            assert result.pair_costs[i] == pytest.approx(exact[i, j], abs=1e-9)
    assert result.cost >= reference.cost - 1e-6
    if k >= len(goals) and not near:
        assert result.cost <= reference.cost + lazy.EPS * len(result) + 1e-6
    if dense and not near:
        assert result.cost == pytest.approx(reference.cost, abs=1e-6)


def sparse_pairs(n: int, m: int, seed: int, *, high: int, density: float) -> tuple:
    """Random integer costs below ``high`` on random pairs (each kept with ``density``) that
    hold a matching of every row: (cost, pairs, the rows' CSR starts, the pairs' rows and
    columns, and their order by row, then cost, ties in random order: as the auction asks)."""
    rng = np.random.default_rng(seed)
    cost = rng.integers(0, high, (n, m)).astype(float)
    pairs = rng.random((n, m)) < density
    pairs[np.arange(n), rng.permutation(m)[:n]] = True
    indptr = np.concatenate([[0], np.cumsum(pairs.sum(axis=1))]).astype(np.int64)
    row, col = np.nonzero(pairs)
    by_cost = np.lexsort((rng.random(row.size), cost[row, col], row))
    return cost, pairs, indptr, row, col, by_cost


@settings(max_examples=150, deadline=None)
@given(st.integers(1, 14), st.integers(0, 4), st.integers(0, 2**32 - 1),
       st.sampled_from([0.01, 0.5, 1.0, 3.0]), st.sampled_from([1.0, 8.0, 64.0]))
def test_the_auction_is_within_n_eps_of_the_optimum_on_its_pairs(n, more, seed, eps,
                                                                 start) -> None:
    """On random sparse pairs with a matching of every row: every row matched to a distinct
    column, each within eps of its least ``cost - v`` (eps-complementary slackness), and the
    total within n * eps of the optimum on those pairs (scipy's Hungarian method); with more
    columns than rows from one phase (``start`` = eps), as `assign_tasks` runs it. Each row's
    pairs are given by cost, least first (ties in any order), as the auction asks."""
    m = n + more
    cost, pairs, indptr, row, col, by_cost = sparse_pairs(n, m, seed, high=40, density=0.3)
    cols = col[by_cost].astype(np.int64)
    v, row_of_col, col_of_row = np.zeros(m), np.full(m, -1), np.full(n, -1)
    assign_kernels.auction(indptr, cols, cost[row, col][by_cost], v, row_of_col, col_of_row, eps,
                           start if more == 0 else eps, 8.0)
    assert sorted(col_of_row.tolist()) == sorted(set(col_of_row.tolist()))
    assert all(row_of_col[col_of_row[i]] == i and pairs[i, col_of_row[i]] for i in range(n))
    reduced = np.where(pairs, cost - v[None, :], np.inf)
    mine = reduced[np.arange(n), col_of_row]
    assert np.all(mine <= reduced.min(axis=1) + eps + 1e-9)
    _, best = linear_sum_assignment(np.where(pairs, cost, 1e6))
    optimum = cost[np.arange(n), best].sum()
    total = cost[np.arange(n), col_of_row].sum()
    assert optimum - 1e-9 <= total <= optimum + n * eps + 1e-9


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2**31 - 1), st.integers(0, 2**31 - 1)), min_size=1,
                max_size=30), st.integers(0, 10), st.integers(0, 2**32 - 1))
def test_the_curve_matching_pairs_every_row_with_a_distinct_column_in_z_order(cells, more,
                                                                              seed) -> None:
    """`_curve_matching`: rows and columns ranked by their Morton key (the bits of row and
    column interleaved, against a bit-by-bit reference), the r-th of n rows to the column at
    rank r * m // n: every row to a distinct column."""
    rng = np.random.default_rng(seed)
    rows = np.array(cells, dtype=np.int64)
    cols = rng.integers(0, 2**31, size=(len(cells) + more, 2))

    def key(cell) -> int:
        return sum(((int(cell[0]) >> b & 1) << (2 * b + 1)) | ((int(cell[1]) >> b & 1) << (2 * b))
                   for b in range(31))

    row_order, col_at = lazy._curve_matching(rows, cols)
    row_keys, col_keys = [key(c) for c in rows], sorted(key(c) for c in cols)
    assert sorted(row_order.tolist()) == list(range(len(rows)))
    assert [row_keys[i] for i in row_order] == sorted(row_keys)
    n, m = len(rows), len(cols)
    assert [key(cols[j]) for j in col_at] == [col_keys[r * m // n] for r in range(n)]
    assert len(set(col_at.tolist())) == n


def reference_auction(indptr, cols, cost, v, row_of_col, col_of_row, eps, start, scale) -> int:
    """The auction as plain Python, every bid a full scan of the row's pairs (in the order
    given), the first least ``cost - v`` column winning: what the kernel's early stop must
    not change."""
    n, e, bids = col_of_row.size, max(start, eps), 0
    while True:
        queue = []
        for i in range(n):
            pairs = range(indptr[i], indptr[i + 1])
            if col_of_row[i] >= 0:
                least = min(cost[q] - v[cols[q]] for q in pairs)
                mine = next(cost[q] - v[cols[q]] for q in pairs if cols[q] == col_of_row[i])
                if mine <= least + e:
                    continue
                row_of_col[col_of_row[i]], col_of_row[i] = -1, -1
            queue.append(i)
        while queue:
            i = queue.pop(0)
            reduced = sorted((cost[q] - v[cols[q]], q) for q in range(indptr[i], indptr[i + 1]))
            u1, j1 = reduced[0][0], cols[reduced[0][1]]
            u2 = reduced[1][0] if len(reduced) > 1 else u1
            v[j1] -= u2 - u1 + e
            bids += 1
            owner = row_of_col[j1]
            row_of_col[j1], col_of_row[i] = i, j1
            if owner >= 0:
                col_of_row[owner] = -1
                queue.append(owner)
        if e <= eps:
            return bids
        e = max(e / scale, eps)


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 10), st.integers(0, 3), st.integers(0, 2**32 - 1),
       st.sampled_from([0.5, 1.0]), st.sampled_from([1.0, 8.0, 64.0]))
def test_the_auctions_early_stop_changes_no_bid(n, more, seed, eps, start) -> None:
    """Pairs given by cost (ties in any order), the kernel makes the very bids of a full scan
    by column (`reference_auction` on the pairs by column): the same matching, prices and
    number of bids; costs with many ties, so that equally cheap columns are common."""
    m = n + more
    cost, _, indptr, row, col, by_cost = sparse_pairs(n, m, seed, high=6, density=0.5)
    start = start if more == 0 else eps
    mine = (np.zeros(m), np.full(m, -1), np.full(n, -1))
    bids = assign_kernels.auction(indptr, col[by_cost].astype(np.int64),
                                  cost[row, col][by_cost], *mine, eps, start, 8.0)
    theirs = (np.zeros(m), np.full(m, -1), np.full(n, -1))
    assert bids == reference_auction(indptr, col, cost[row, col], *theirs, eps, start, 8.0)
    for a, b in zip(mine, theirs, strict=True):
        assert a.tolist() == b.tolist()


def test_a_bad_candidates_count_is_a_typed_error() -> None:
    grid = GridMap.from_ascii("...")
    for bad in (0, -1, 1.5):
        with ak.use(ak.Config({CANDIDATES: ak.Value(bad)})), \
                pytest.raises(OptionError, match="candidates"):
            assign_tasks(grid, [(0, 0)], [(0, 2)])


def test_verify_without_an_estimate_leaves_the_exact_method_as_it_is() -> None:
    grid = maps.random_warehouse(40, 40, seed=3, clutter=0.1)
    free = grid.free_cells()
    cells = [free[i] for i in np.random.default_rng(3).choice(len(free), 60, replace=False)]
    exact = assign_tasks(grid, cells[:30], cells[30:])
    with ak.use(ak.Config({VERIFY: ak.Value(1)})) as run:
        result = assign_tasks(grid, cells[:30], cells[30:])
    assert dict(result) == dict(exact) and result.cost == exact.cost and result.bounded == []
    assert VERIFY not in run.stats or run.stats[VERIFY].executed == 0


@pytest.mark.parametrize("model", [{ESTIMATE: "value:0"}, {ESTIMATE: "value:4"},
                                   {CANDIDATES: "value:8"},
                                   {ESTIMATE: "value:0", CANDIDATES: "value:8"}])
def test_a_gap_under_a_cost_model_is_not_consulted_nor_recorded_as_run(model) -> None:
    """``:gap`` is the exact solver's stopping rule: under ``:estimate`` / ``:candidates`` it
    does nothing, so it is not recorded as run (a study then sees its levels as one) and even
    a bad level is not read; ``:verify`` there is recorded whenever it is in force."""
    grid = maps.random_warehouse(40, 40, seed=3, clutter=0.1)
    free = grid.free_cells()
    cells = [free[i] for i in np.random.default_rng(3).choice(len(free), 60, replace=False)]
    with ak.use(ak.Config(model)):
        alone = assign_tasks(grid, cells[:30], cells[30:])
    for gap in (0.05, 2.0):  # 2.0 is no allowed gap: an error, were it read
        with ak.use(ak.Config({**model, GAP: ak.Value(gap), VERIFY: "value:1"})) as run:
            result = assign_tasks(grid, cells[:30], cells[30:])
        assert GAP not in run.stats or run.stats[GAP].entries == 0
        assert run.stats[VERIFY].executed == 1
    with ak.use(ak.Config({**model, GAP: "value:0.05"})), \
            mock.patch.object(lazy.ak, "active", wraps=ak.active) as active:
        result = assign_tasks(grid, cells[:30], cells[30:])
    assert dict(result) == dict(alone) and result.cost == alone.cost
    assert GAP not in {c.args[0] for c in active.call_args_list}


def test_the_exact_method_looks_up_every_assignment_site() -> None:
    """A study keeps only the sites its exact run looked up (hotspots: "never ran"): the exact
    method consults ``:gap`` (its stopping rule) and also ``:estimate``, ``:candidates`` and
    ``:verify``, which apply only in a version that sets them."""
    grid = maps.random_warehouse(20, 20, seed=1)
    free = grid.free_cells()
    with mock.patch.object(lazy.ak, "active", wraps=ak.active) as active:
        assign_tasks(grid, free[:5], free[5:10])
    assert {c.args[0] for c in active.call_args_list} == {GAP, ESTIMATE, CANDIDATES, VERIFY}


def test_a_bad_verify_is_a_typed_error() -> None:
    grid = GridMap.from_ascii("...")
    for bad in (0, -1, 1.5):
        with ak.use(ak.Config({ESTIMATE: ak.Value(0), VERIFY: ak.Value(bad)})), \
                pytest.raises(OptionError, match="verify"):
            assign_tasks(grid, [(0, 0)], [(0, 2)])


def test_a_bad_estimate_is_a_typed_error() -> None:
    grid = GridMap.from_ascii("...")
    for bad in (-1, 1.5, -2):
        with ak.use(ak.Config({ESTIMATE: ak.Value(bad)})), pytest.raises(OptionError,
                                                                         match="estimate"):
            assign_tasks(grid, [(0, 0)], [(0, 2)])


def test_a_bad_gap_is_a_typed_error() -> None:
    grid = GridMap.from_ascii("...")
    for bad in (-0.1, 1.0, 2):
        with ak.use(ak.Config({GAP: ak.Value(bad)})), pytest.raises(OptionError, match="gap"):
            assign_tasks(grid, [(0, 0)], [(0, 2)])


def test_a_robot_on_its_goal_costs_nothing_and_is_assigned_there() -> None:
    grid = maps.random_warehouse(20, 20, seed=1)
    free = grid.free_cells()
    result = assign(grid, [free[0], free[50]], [free[50], free[0]])
    assert dict(result) == {0: 1, 1: 0} and result.cost == 0
