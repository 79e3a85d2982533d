"""Search strategies: which versions to measure. A strategy only chooses configs; measuring,
storing and resuming are the study's job (``evaluate`` returns a stored result when it has one).

Add a strategy by implementing `Strategy` (a ``name``, an upper bound ``estimate`` for the
progress bar, and ``search``) and passing the object to `explore`, or registering it in
`STRATEGIES`. A strategy that measures exactly its estimate says so with ``exhaustive = True``
(the progress bar then shows it as the total, not as "up to").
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
Rung = tuple[Knob, float, float]  # a site's level, with its cost and error alone
Point = tuple[int, ...]  # a combination: per site, 0 (exact) or the number of its rung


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
    exhaustive = True  # it measures exactly `estimate` versions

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
    2. Hill climbing over combinations, a point giving each site a rung of its ladder (or
       exact), from several starts: the best single-site version, every site at its best
       rung, and the next `starts` - 1 best single-site versions. The neighbours of a point
       move one site to any other rung (a coordinate move, which steps over a rung that breaks
       the budget in combination) or trade a rung between two sites (one up, one down, so
       error budget moves to where it buys most). They are tried most promising first (those
       a simple model -- errors alone add up, costs alone multiply -- predicts within the
       budget, cheapest first; the model orders, it never rules out), and the climb moves to
       the first that is within the budget and cheaper. It never moves back to a point a climb
       stood on (a tabu list): a later start climbs only where no earlier one went.
    3. A final pass around the best point: every point within one rung of it on every site
       (moves of several sites at once), most promising first; a cheaper one found there is
       climbed from again.

    Versions measured already are not measured again, and the search stops at `estimate`
    versions, so that is a true upper bound.
    """

    name = "greedy"

    def __init__(self, starts: int = 2, patience: int = 2, rounds: int = 4) -> None:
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

    def _ladders(self, space: Space, measure: _Capped, goal: Goal) -> dict[str, list[Rung]]:
        """Phase 1: each site's rungs (level, cost and error alone), in climbing order."""
        ladders: dict[str, list[Rung]] = {}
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
                    ladder.append((level, c, version.train.mean_error or 0.0))
        return ladders

    def _combine(self, ladders: dict[str, list[Rung]], measure: _Capped, goal: Goal) -> None:
        """Phases 2 and 3 over the sites with a ladder."""
        climb = _Climb({site: ladder for site, ladder in ladders.items() if ladder}, measure, goal)
        starts = climb.starts(self.starts)
        best = starts[0]
        for start in starts:
            if start not in climb.visited and climb.cost(start) is not None:
                best = min(best, climb.descend(start), key=climb.score)
        while True:  # phase 3: the box around the best point, most promising first
            better = next((p for p in climb.promising(best, _box(best, climb.tops))
                           if climb.score(p) < climb.score(best)), None)
            if better is None:
                return
            best = climb.descend(better)


class _Climb:
    """Phase 2 and 3's state: the ladders, the points measured so far and the points a climb
    stood on. A point gives each site 0 (exact) or the number of one of its rungs.

    A simple model orders the points to try: a point's errors alone add up and its costs alone
    multiply (nested work). Points the model predicts within the budget come first, cheapest
    first; a point the model predicts no cheaper than where the climb stands is not tried
    (costs are what the model gets right; errors, which interact, never rule a point out)."""

    def __init__(self, ladders: dict[str, list[Rung]], measure: _Capped, goal: Goal) -> None:
        self.sites = list(ladders)
        self.rungs = list(ladders.values())
        self.tops = [len(r) for r in self.rungs]
        self.measure = measure
        self.goal = goal
        self.known: dict[Point, float | None] = {}
        self.visited: set[Point] = set()

    def cost(self, point: Point) -> float | None:
        """The measured cost of ``point`` (1 for the exact baseline), None outside the budget."""
        if not any(point):
            return 1.0
        if point not in self.known:
            knobs = {site: self.rungs[i][r - 1][0]
                     for i, (site, r) in enumerate(zip(self.sites, point, strict=True)) if r}
            version = self.measure(Config(knobs))
            c = self.goal.cost(version.train)
            self.known[point] = c if _acceptable(version, self.goal) and c is not None else None
        return self.known[point]

    def score(self, point: Point) -> float:
        c = self.cost(point)
        return 1.0 if c is None else c  # outside the budget: no better than exact

    def alone(self, i: int, rung: int) -> float:
        return self.rungs[i][rung - 1][1] if rung else 1.0

    def predicted(self, point: Point) -> float:
        return math.prod(self.alone(i, r) for i, r in enumerate(point))

    def promising(self, at: Point, points: list[Point]) -> list[Point]:
        """``points`` the model predicts cheaper than ``at``, not stood on, most promising first."""
        bound, here = self.goal.max_error, self.predicted(at)

        def order(point: Point) -> tuple[bool, float]:
            error = sum(self.rungs[i][r - 1][2] for i, r in enumerate(point) if r)
            return bound is not None and error > bound, self.predicted(point)

        return sorted((p for p in points if p not in self.visited and self.predicted(p) < here),
                      key=order)

    def starts(self, singles: int) -> list[Point]:
        """The best single-site point, every site at its best rung, then the next best
        single-site points (``singles`` of them in all)."""
        n = len(self.sites)
        best = [min(range(1, top + 1), key=partial(self.alone, i)) for i, top in enumerate(self.tops)]
        order = sorted(range(n), key=lambda i: self.alone(i, best[i]))
        points = [tuple(best[i] if j == i else 0 for j in range(n)) for i in order[:singles]]
        points.insert(1, tuple(best))
        return points

    def descend(self, start: Point) -> Point:
        """A climb from ``start`` (within the budget) to the first promising neighbour that is
        within the budget and cheaper, until there is none. It never moves to a point a climb
        stood on: from there it would only retrace a known way."""
        current, current_cost = start, self.cost(start)
        assert current_cost is not None
        self.visited.add(current)
        while True:
            for point in self.promising(current, _neighbours(current, self.tops)):
                c = self.cost(point)
                if c is not None and c < current_cost:
                    current, current_cost = point, c
                    self.visited.add(current)
                    break
            else:
                return current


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


def _neighbours(point: Point, tops: list[int]) -> list[Point]:
    """Points with one site at any other rung, or one site a rung up and another a rung down
    (``tops``: each site's highest rung)."""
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


def _box(point: Point, tops: list[int]) -> list[Point]:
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
