"""Search strategies: which versions to measure. A strategy only chooses configs; measuring,
storing and resuming are the study's job (``evaluate`` returns a stored result when it has one).

Add a strategy by implementing `Strategy` (a ``name``, an upper bound ``estimate`` for the
progress bar, and ``search``) and passing the object to `explore`, or registering it in
`STRATEGIES`.
"""

from __future__ import annotations

import itertools
import math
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
    """A climb after ACCEPT's relaxation search and OpenTuner's hill climbers, in three phases.

    1. Each site alone, climbing its levels in order (a level that skips the same iterations
       as one measured already is not measured again). A level that breaks the budget (error,
       failures, a constraint) does not end the climb at once: it ends after `patience`
       such levels in a row, since a loop's error need not grow with its rate (over a short
       loop a higher rate can skip better-placed iterations). A level that merely gains nothing
       does not end it either (a low rate often costs only overhead where a higher one pays).
       A site's *ladder* is its levels within the budget that save alone and carry no note.
    2. Steepest-descent hill climbing over combinations, a point giving each site a rung of its
       ladder (or exact), from several starts: every site at its best rung, and each of the
       `starts` best single-site versions. The neighbours of a point move one site to any
       other rung (a coordinate move, which steps over a rung that breaks the budget) or trade
       a rung between two sites (one up, one down), which lets error budget move to where it
       buys most. The climb moves to the cheapest neighbour within the budget while that is
       cheaper than where it is.
    3. A final pass around the best point: every point within one rung of it on every site,
       most promising first (the product of the rungs' costs alone); a cheaper one found there
       is climbed from again.

    Versions measured already are not measured again, and the search stops at `estimate`
    versions, so that is a true upper bound.
    """

    name = "greedy"

    def __init__(self, starts: int = 3, patience: int = 2, rounds: int = 4) -> None:
        self.starts = starts
        self.patience = patience
        self.rounds = rounds

    def estimate(self, space: Space) -> int:
        """The single-site sweep plus `rounds` full neighbourhoods, at most the grid."""
        n = len(space.dimensions)
        sweep = sum(len(d.levels) for d in space.dimensions)
        climb = self.rounds * (sweep + n * (n - 1)) if n > 1 else 0
        return min(space.grid_size, sweep + climb)

    def search(self, space: Space, evaluate: Evaluate, goal: Goal) -> None:
        measure = _Capped(evaluate, self.estimate(space))
        try:
            ladders = self._ladders(space, measure, goal)
            if sum(1 for ladder in ladders.values() if ladder) >= 2:
                self._combine(ladders, measure, goal)
        except _Spent:
            return

    def _ladders(self, space: Space, measure: _Capped, goal: Goal) -> dict[str, list[tuple[Knob, float]]]:
        """Phase 1: each site's (level, cost alone) rungs, in climbing order."""
        ladders: dict[str, list[tuple[Knob, float]]] = {}
        for dim in space.dimensions:
            ladder = ladders[dim.site] = []
            broken = 0
            for level in dim.levels:
                note = dim.note(level)
                if (note or "").startswith(SAME_AS):
                    continue  # the same version as a level measured already
                version = measure(Config({dim.site: level}))
                if not _acceptable(version, goal):
                    broken += 1
                    if broken >= self.patience:
                        break
                    continue
                broken = 0
                c = goal.cost(version.train)
                if c is not None and c < 1.0 and note is None:
                    ladder.append((level, c))
        return ladders

    def _combine(self, ladders: dict[str, list[tuple[Knob, float]]], measure: _Capped,
                 goal: Goal) -> None:
        """Phases 2 and 3 over the sites with a ladder."""
        sites = [site for site, ladder in ladders.items() if ladder]
        rungs = [ladders[s] for s in sites]
        tops = [len(r) for r in rungs]
        known: dict[tuple[int, ...], float | None] = {}

        def cost(point: tuple[int, ...]) -> float | None:
            if not any(point):
                return 1.0  # every site exact: the baseline, not a version
            if point not in known:
                knobs = {s: rungs[i][r - 1][0] for i, (s, r) in enumerate(zip(sites, point, strict=True)) if r}
                version = measure(Config(knobs))
                c = goal.cost(version.train)
                known[point] = c if _acceptable(version, goal) and c is not None else None
            return known[point]

        def score(point: tuple[int, ...]) -> float:
            c = cost(point)
            return 1.0 if c is None else c  # outside the budget: no better than exact

        def alone(i: int, rung: int) -> float:
            return rungs[i][rung - 1][1] if rung else 1.0

        def single(i: int, rung: int) -> tuple[int, ...]:
            return tuple(rung if j == i else 0 for j in range(len(sites)))

        best_rung = [min(range(1, top + 1), key=partial(alone, i)) for i, top in enumerate(tops)]
        singles = sorted(range(len(sites)), key=lambda i: alone(i, best_rung[i]))
        starts = [single(i, best_rung[i]) for i in singles[: self.starts]]
        starts.insert(1, tuple(best_rung))
        best = starts[0]
        for start in starts:
            if cost(start) is not None:
                best = min(best, _descend(start, cost, tops), key=score)
        while True:  # phase 3: the box around the best point, most promising first
            box = sorted(_box(best, tops), key=lambda p: math.prod(alone(i, r) for i, r in enumerate(p)))
            better = next((p for p in box if score(p) < score(best)), None)
            if better is None:
                return
            best = _descend(better, cost, tops)


class _Spent(Exception):
    """The search reached its own cap on versions (`Greedy.estimate`)."""


class _Capped:
    """``evaluate`` asked once per version (then answered from memory), up to ``cap`` versions."""

    def __init__(self, evaluate: Evaluate, cap: int) -> None:
        self._evaluate = evaluate
        self._cap = cap
        self._results: dict[Config, VersionResult] = {}

    def __call__(self, config: Config) -> VersionResult:
        result = self._results.get(config)
        if result is None:
            if len(self._results) >= self._cap:
                raise _Spent
            result = self._results[config] = self._evaluate(config)
        return result


def _descend(start: tuple[int, ...], cost: Callable[[tuple[int, ...]], float | None],
             tops: list[int]) -> tuple[int, ...]:
    """Steepest descent from ``start`` (within the budget) to a point no neighbour improves on."""
    current, current_cost = start, cost(start)
    assert current_cost is not None
    while True:
        moves = [(c, p) for p in _neighbours(current, tops) if (c := cost(p)) is not None]
        cheapest = min(moves, default=None)
        if cheapest is None or cheapest[0] >= current_cost:
            return current
        current_cost, current = cheapest


def _neighbours(point: tuple[int, ...], tops: list[int]) -> list[tuple[int, ...]]:
    """Points with one site at any other rung, or one site a rung up and another a rung down."""
    out = []
    n = len(point)
    for i in range(n):
        for rung in range(tops[i] + 1):
            if rung != point[i]:
                out.append(point[:i] + (rung,) + point[i + 1:])
    for i in range(n):
        for j in range(n):
            if i != j and point[i] < tops[i] and point[j] > 0:
                moved = list(point)
                moved[i] += 1
                moved[j] -= 1
                out.append(tuple(moved))
    return out


def _box(point: tuple[int, ...], tops: list[int]) -> list[tuple[int, ...]]:
    """Every point within one rung of ``point`` on every site (``point`` itself left out)."""
    ranges = [range(max(0, r - 1), min(top, r + 1) + 1) for r, top in zip(point, tops, strict=True)]
    return [p for p in itertools.product(*ranges) if p != point and any(p)]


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
