"""Searches of a small neighbourhood (`nearest_costs`) and the assignment estimate built on them:
exact where they settle a pair, a true lower bound elsewhere, the nearest pairs always exact."""

from __future__ import annotations

from fractions import Fraction
from math import floor

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import approxkit as ak
from robotics import GridMap, OptionError, maps
from robotics.fleets.assign import GOALS, NEAR_PAIRS, cost_matrix
from robotics.planning.fields import field_matrix, nearest_costs
from robotics.testing import grids


@settings(max_examples=150)
@given(grids(max_size=12, density=0.35), st.data(), st.booleans(), st.integers(1, 5),
       st.integers(1, 2))
def test_nearest_costs_settle_the_nearest_exactly_and_bound_the_rest(
        grid: GridMap, data: st.DataObject, diagonal: bool, count: int, workers: int) -> None:
    free = [grid.index_of(c) for c in grid.free_cells()]
    sources = np.array(data.draw(st.lists(st.sampled_from(free), min_size=1, max_size=5)))
    targets = np.array(data.draw(st.lists(st.sampled_from(free), min_size=1, max_size=9)))
    exact = field_matrix(grid, sources, targets, diagonal=diagonal)
    near, bounds = nearest_costs(grid, sources, targets, count, diagonal=diagonal,
                                 workers=workers)
    for j in range(sources.size):
        settled = np.isfinite(near[:, j])
        assert np.array_equal(near[settled, j], exact[settled, j])
        reachable = set(targets[np.isfinite(exact[:, j])].tolist())
        assert len(set(targets[settled].tolist())) >= min(count, len(reachable))
        # the settled targets are the nearest: none farther than the bound, the rest not nearer
        assert np.all(near[settled, j] <= bounds[j])
        assert np.all(exact[~settled, j] >= bounds[j])


def test_a_bad_count_is_a_typed_error() -> None:
    grid = GridMap.from_ascii("...")
    for bad in (0, -1, 1.5, True):
        with pytest.raises(OptionError, match="count"):
            nearest_costs(grid, np.array([grid.index_of((0, 0))]),
                          np.array([grid.index_of((0, 2))]), bad)  # type: ignore[arg-type]


@settings(max_examples=25)
@given(st.integers(0, 10_000), st.integers(2, 40), st.sampled_from([Fraction(1, 2),
                                                                    Fraction(3, 4)]))
def test_skipped_goals_get_their_nearest_pairs_exact(seed: int, n: int, rate: Fraction) -> None:
    grid = maps.random_warehouse(24, 30, seed=seed % 5, clutter=0.1)
    free = grid.free_cells()
    cells = [free[i] for i in np.random.default_rng(seed).choice(len(free), 2 * n, replace=False)]
    starts, goals = cells[:n], cells[n:]
    exact = cost_matrix(grid, starts, goals)
    with ak.use(ak.Config({GOALS: ak.Modulo(float(rate))})):
        estimated = cost_matrix(grid, starts, goals)
    # modulo runs iteration j iff floor((j + 1) rate) == floor(j rate)
    skipped = [j for j in range(n) if floor((j + 1) * rate) != floor(j * rate)]
    finite = np.isfinite(exact)
    assert np.array_equal(np.isfinite(estimated), finite)
    assert np.all(estimated[finite] <= exact[finite])
    same = estimated == exact
    assert all(same[:, j].all() for j in range(n) if j not in skipped)
    if n - len(skipped) < 2 * NEAR_PAIRS:
        return  # a sparse fleet: no near searches (the bounds are checked above)
    for j in skipped:  # each skipped goal's nearest robots
        _nearest_are_exact(exact[:, j], same[:, j])
    for i in range(n):  # each robot's nearest skipped goals
        _nearest_are_exact(exact[i, skipped], same[i, skipped])


def _nearest_are_exact(costs: np.ndarray, same: np.ndarray) -> None:
    """The entries strictly nearer than the NEAR_PAIRS-th nearest reachable one are exact,
    and at least NEAR_PAIRS (or all reachable ones) are."""
    reachable = np.sort(costs[np.isfinite(costs)])
    if reachable.size == 0:
        return
    kth = reachable[min(NEAR_PAIRS, reachable.size) - 1]
    assert same[costs < kth].all()
    assert np.count_nonzero(same & np.isfinite(costs)) >= min(NEAR_PAIRS, reachable.size)
