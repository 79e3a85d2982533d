"""The greedy strategy on synthetic landscapes: a version's cost and error come from a formula,
so what the search measures, and what it finds, is known without timing anything."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence

from hypothesis import given
from hypothesis import strategies as st

from approxkit.config import Config
from approxkit.explore.model import Goal, VersionResult
from approxkit.explore.space import Dimension, Space
from approxkit.explore.strategies import Greedy
from approxkit.explore.summary import Metrics
from approxkit.knobs import Modulo

Point = tuple[int, ...]  # per site: 0 = exact, i = its i-th level
Landscape = Callable[[Point], tuple[float, float]]  # point -> (cost vs exact, mean error)


def space_of(levels_per_site: Sequence[int]) -> Space:
    return Space(tuple(
        Dimension(f"synthetic.f:s{i}", tuple(Modulo(round(0.1 * (k + 1), 1)) for k in range(n)))
        for i, n in enumerate(levels_per_site)))


def point_of(space: Space, config: Config) -> Point:
    return tuple(0 if d.site not in config.knobs else d.levels.index(config.knobs[d.site]) + 1
                 for d in space.dimensions)


def metrics(cost: float, error: float) -> Metrics:
    return Metrics("train", 1, 1, 1, 1 / cost, None, 1 / cost, 1.0, cost, 1 - cost, None, 1.0,
                   cost, error, error, 0.0, 0.0, 0)


def run_greedy(space: Space, landscape: Landscape, bound: float,
               greedy: Greedy | None = None) -> tuple[list[Point], Point | None]:
    """The points greedy measured, in order, and the cheapest of them within ``bound``."""
    measured: list[Point] = []

    def evaluate(config: Config) -> VersionResult:
        point = point_of(space, config)
        measured.append(point)
        return VersionResult(config, metrics(*landscape(point)))

    (greedy or Greedy()).search(space, evaluate, Goal("energy", bound))
    within = [p for p in set(measured) if landscape(p)[1] <= bound]
    return measured, min(within, key=lambda p: landscape(p)[0], default=None)


def grid_best(space: Space, landscape: Landscape, bound: float) -> Point:
    points = itertools.product(*(range(len(d.levels) + 1) for d in space.dimensions))
    return min((p for p in points if any(p) and landscape(p)[1] <= bound),
               key=lambda p: landscape(p)[0])


def additive(costs: Sequence[Sequence[float]], errors: Sequence[Sequence[float]]) -> Landscape:
    """Costs multiply (nested work), errors add; index 0 of each site is exact (1.0, 0.0)."""
    def landscape(point: Point) -> tuple[float, float]:
        return (math.prod(costs[i][r] for i, r in enumerate(point)),
                sum(errors[i][r] for i, r in enumerate(point)))
    return landscape


def test_a_rung_over_budget_is_stepped_over_alone_and_in_combination() -> None:
    # site 0's error is not monotonic in its level (as over a short loop): level 2 breaks the
    # budget, level 3 fits and saves more; the best version combines level 3 with site 1
    costs = [[1.0, 0.9, 0.7, 0.5], [1.0, 0.8, 0.6]]
    errors = [[0.0, 0.01, 0.08, 0.03], [0.0, 0.01, 0.02]]
    landscape, space = additive(costs, errors), space_of([3, 2])
    measured, best = run_greedy(space, landscape, 0.05)
    assert best == grid_best(space, landscape, 0.05) == (3, 2)
    assert len(set(measured)) == len(measured)  # nothing measured twice


def test_a_coordinate_move_jumps_over_a_combination_over_budget() -> None:
    # with site 1 at its level, site 0's levels 1 and 2 break the budget and level 3 fits:
    # one site moved to *any* rung reaches (3, 1), a rung at a time would stop at (0, 1)
    alone = {(1, 0): 0.6, (2, 0): 0.8, (3, 0): 0.9, (0, 1): 0.7}

    def landscape(point: Point) -> tuple[float, float]:
        if point == (3, 1):
            return 0.3, 0.01
        return (alone[point], 0.01) if point in alone else (0.2, 1.0)

    space = space_of([3, 1])
    _, best = run_greedy(space, landscape, 0.03)
    assert best == grid_best(space, landscape, 0.03) == (3, 1)


def test_the_sweep_of_a_site_ends_after_patience_levels_over_budget_in_a_row() -> None:
    errors = [[0.0, 0.01, 0.2, 0.01, 0.3, 0.4, 0.01], [0.0, 0.01]]
    costs = [[1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4], [1.0, 0.9]]
    space = space_of([6, 1])
    measured, _ = run_greedy(space, additive(costs, errors), 0.05)
    singles_of_0 = [p[0] for p in measured if p[1] == 0]
    assert singles_of_0 == [1, 2, 3, 4, 5]  # one over budget is passed, two in a row end it
    measured, _ = run_greedy(space, additive(costs, errors), 0.05, Greedy(patience=1))
    assert [p[0] for p in measured if p[1] == 0] == [1, 2]


def test_the_final_box_pass_finds_a_move_of_several_sites() -> None:
    # from the best single-site point (1, 0, 0) both coordinate moves that add a site are over
    # the budget, and the start with every site on is too; (0, 1, 1) -- two sites on, one
    # off: neither a coordinate move nor a trade -- fits and is the cheapest version. With
    # one single-site start, only the pass over the box around (1, 0, 0) finds it
    fits = {(1, 0, 0): 0.7, (0, 1, 0): 0.8, (0, 0, 1): 0.8, (0, 1, 1): 0.6}

    def landscape(point: Point) -> tuple[float, float]:
        return (fits[point], 0.01) if point in fits else (0.2, 1.0)

    space = space_of([1, 1, 1])
    _, best = run_greedy(space, landscape, 0.03, Greedy(starts=1))
    assert best == grid_best(space, landscape, 0.03) == (0, 1, 1)


def test_points_the_cost_model_predicts_costlier_are_not_tried() -> None:
    # costs alone multiply exactly here and every combination fits: from the best point,
    # moving a site down a rung is predicted (and is) costlier, so the search measures far
    # fewer versions than the grid and still finds its best
    costs = [[1.0, 0.9, 0.8, 0.7, 0.6], [1.0, 0.95, 0.9, 0.85, 0.8], [1.0, 0.9, 0.85, 0.8, 0.75]]
    errors = [[0.0] * 5] * 3
    landscape, space = additive(costs, errors), space_of([4, 4, 4])
    measured, best = run_greedy(space, landscape, 0.5)
    assert best == grid_best(space, landscape, 0.5) == (4, 4, 4)
    assert len(measured) <= 20 < space.grid_size  # 12 of them the single-site sweep


@st.composite
def landscapes(draw: st.DrawFn) -> tuple[Space, Landscape, float]:
    n = draw(st.integers(2, 4))
    sizes = [draw(st.integers(1, 5)) for _ in range(n)]
    unit = st.floats(0.05, 1.0)
    costs = [[1.0, *sorted((draw(unit) for _ in range(k)), reverse=True)] for k in sizes]
    errors = [[0.0, *(draw(st.floats(0.0, 0.5)) for _ in range(k))] for k in sizes]
    return space_of(sizes), additive(costs, errors), draw(st.floats(0.01, 1.0))


def swept(space: Space, landscape: Landscape, bound: float, patience: int = 2) -> list[Point]:
    """The single-site versions the sweep reaches: each site's levels in order, until
    ``patience`` of them in a row are over the bound."""
    out: list[Point] = []
    n = len(space.dimensions)
    for i, dim in enumerate(space.dimensions):
        over = 0
        for level in range(1, len(dim.levels) + 1):
            point = tuple(level if j == i else 0 for j in range(n))
            out.append(point)
            over = over + 1 if landscape(point)[1] > bound else 0
            if over == patience:
                break
    return out


@given(landscapes())
def test_greedy_measures_each_version_once_within_its_estimate_and_beats_every_single(
        case: tuple[Space, Landscape, float]) -> None:
    space, landscape, bound = case
    measured, best = run_greedy(space, landscape, bound)
    assert len(set(measured)) == len(measured) <= Greedy().estimate(space) <= space.grid_size
    assert all(any(p) for p in measured)  # the exact baseline is not a version
    singles = swept(space, landscape, bound)
    assert measured[:len(singles)] == singles
    within = [landscape(p)[0] for p in singles if landscape(p)[1] <= bound]
    if within:
        assert best is not None and landscape(best)[0] <= min(within)
