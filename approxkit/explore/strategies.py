"""Search strategies: which versions to measure. A strategy only chooses configs; measuring,
storing and resuming are the study's job (``evaluate`` returns a stored result when it has one).

Add a strategy by implementing `Strategy` (a ``name``, an upper bound ``estimate`` for the
progress bar, and ``search``) and passing the object to `explore`, or registering it in
`STRATEGIES`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

from approxkit.config import Config
from approxkit.explore.errors import ExploreError
from approxkit.explore.model import Goal, VersionResult
from approxkit.explore.space import Space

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
    """ACCEPT's relaxation search: each site alone, climbing its levels in order, stops at the
    first level that breaks the budget (error, failures, a constraint) or gains nothing over the
    level below; then the best level of every site are combined. If the combination breaks the
    budget, the site whose best level gained least is dropped and the rest retried."""

    name = "greedy"

    def estimate(self, space: Space) -> int:
        return sum(len(d.levels) for d in space.dimensions) + max(0, len(space.dimensions) - 1)

    def search(self, space: Space, evaluate: Evaluate, goal: Goal) -> None:
        best: dict[str, tuple[float, Config]] = {}
        for dim in space.dimensions:
            floor = 1.0
            for level in dim.levels:
                version = evaluate(Config({dim.site: level}))
                gain = goal.gain(version.train)
                if not _acceptable(version, goal) or gain is None or gain <= floor:
                    break
                floor = gain
                best[dim.site] = (gain, version.config)
        chosen = sorted(best.items(), key=lambda item: -item[1][0])
        while len(chosen) > 1:
            combined: dict[str, str] = {}
            for _, (_, config) in chosen:
                combined.update(config.to_dict())
            if _acceptable(evaluate(Config(combined)), goal):
                return
            chosen.pop()  # the site that gained least on its own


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
