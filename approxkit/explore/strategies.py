"""Search strategies: which versions to measure. A strategy only chooses configs; measuring,
storing and resuming are the study's job (``evaluate`` returns a stored result when it has one).

Add a strategy by implementing `Strategy` (a ``name``, an upper bound ``estimate`` for the
progress bar, and ``search``) and passing the object to `explore`, or registering it in
`STRATEGIES`.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Protocol, runtime_checkable

from approxkit.config import Config
from approxkit.explore.errors import ExploreError
from approxkit.explore.model import Goal, VersionResult
from approxkit.explore.space import SAME_AS, Space
from approxkit.knobs import Knob

Evaluate = Callable[[Config], VersionResult]


@runtime_checkable
class Strategy(Protocol):
    name: str

    def estimate(self, space: Space) -> int:
        """An upper bound on the number of versions `search` measures."""
        ...

    def search(self, space: Space, evaluate: Evaluate, goal: Goal) -> None:
        """Call ``evaluate(config)`` for every version worth measuring."""
        ...


class Grid:
    """Every combination of levels (each site exact or at one of its levels)."""

    name = "grid"

    def estimate(self, space: Space) -> int:
        return space.grid_size

    def search(self, space: Space, evaluate: Evaluate, goal: Goal) -> None:
        for config in space.grid():
            evaluate(config)


class Greedy:
    """A climb in two phases, after ACCEPT's relaxation search and OpenTuner's hill climbers.

    1. Each site alone, climbing its levels in order; it stops at the first level that breaks
       the budget (error, failures, a constraint), *not* at a level that merely gains nothing
       (a low perforation rate often only costs overhead where a higher one pays). A site's
       *ladder* is its levels that were within the budget, saved alone and carry no note.
    2. Steepest-descent hill climbing over the combination, a point giving each site a rung
       of its ladder (or exact). It starts from the better of the best single-site version
       and every site at its best rung; the neighbours of a point move one site a rung up or
       down, or trade a rung between two sites (one up, one down), which lets error budget move
       to where it buys most. It moves to the cheapest neighbour within the budget while that
       is cheaper than where it is. Versions already measured are not measured again.
    """

    name = "greedy"

    def estimate(self, space: Space) -> int:
        n = len(space.dimensions)
        climb = sum(len(d.levels) for d in space.dimensions) + (1 + 4 * n * n if n > 1 else 0)
        return min(space.grid_size, climb)  # never more versions than there are

    def search(self, space: Space, evaluate: Evaluate, goal: Goal) -> None:
        ladders: dict[str, list[Knob]] = {}
        cost: dict[tuple[tuple[str, Knob], ...], float] = {}
        for dim in space.dimensions:
            ladder = ladders[dim.site] = []
            for level in dim.levels:
                if (dim.note(level) or "").startswith(SAME_AS):
                    continue  # the same version as a level measured already
                version = evaluate(Config({dim.site: level}))
                if not _acceptable(version, goal):
                    break
                c = goal.cost(version.train)
                if c is not None and c < 1.0 and dim.note(level) is None:
                    ladder.append(level)
                    cost[((dim.site, level),)] = c
        sites = [site for site, ladder in ladders.items() if ladder]
        if len(sites) < 2:
            return
        def rung_cost(site: str, rung: int) -> float:
            return cost[((site, ladders[site][rung - 1]),)]

        best_rung = {s: min(range(1, len(ladders[s]) + 1), key=partial(rung_cost, s)) for s in sites}

        def point_cost(point: tuple[int, ...]) -> float | None:
            knobs = {s: ladders[s][r - 1] for s, r in zip(sites, point, strict=True) if r}
            if not knobs:
                return 1.0
            version = evaluate(Config(knobs))
            c = goal.cost(version.train)
            return c if _acceptable(version, goal) and c is not None else None

        solo = min(sites, key=lambda s: rung_cost(s, best_rung[s]))
        current = tuple(best_rung[s] if s == solo else 0 for s in sites)
        current_cost = point_cost(current) or 1.0
        together = tuple(best_rung[s] for s in sites)
        together_cost = point_cost(together)
        if together_cost is not None and together_cost < current_cost:
            current, current_cost = together, together_cost
        seen = {current}
        while True:
            best: tuple[float, tuple[int, ...]] | None = None
            for point in _neighbours(current, [len(ladders[s]) for s in sites]):
                if point in seen:
                    continue
                seen.add(point)
                c = point_cost(point)
                if c is not None and c < current_cost and (best is None or c < best[0]):
                    best = (c, point)
            if best is None:
                return
            current_cost, current = best


def _neighbours(point: tuple[int, ...], tops: list[int]) -> list[tuple[int, ...]]:
    """Points one rung up or down on one site, or one up on a site and one down on another."""
    out = []
    n = len(point)
    for i in range(n):
        for step in (1, -1):
            if 0 <= point[i] + step <= tops[i]:
                out.append(point[:i] + (point[i] + step,) + point[i + 1:])
    for i in range(n):
        for j in range(n):
            if i != j and point[i] < tops[i] and point[j] > 0:
                moved = list(point)
                moved[i] += 1
                moved[j] -= 1
                out.append(tuple(moved))
    return out


def _acceptable(version: VersionResult, goal: Goal) -> bool:
    return not version.rejected and goal.within_budget(version.train)


STRATEGIES: dict[str, Callable[[], Strategy]] = {"grid": Grid, "greedy": Greedy}


def get_strategy(strategy: str | Strategy) -> Strategy:
    """A strategy object from its name (``grid``, ``greedy``) or the object itself."""
    if isinstance(strategy, str):
        factory = STRATEGIES.get(strategy)
        if factory is None:
            raise ExploreError(f"unknown strategy {strategy!r}; allowed: {', '.join(STRATEGIES)}")
        return factory()
    if not isinstance(strategy, Strategy):
        raise ExploreError(f"strategy {strategy!r} has no name/estimate/search; see explore.Strategy")
    return strategy
