"""The result model of a study: one `VersionResult` per explored version, in a `Study`.

Renderers (tables, JSON, plots) take these objects; the store rebuilds them from raw records,
so a stored study re-renders exactly as it was shown.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from approxkit.config import Config
from approxkit.explore.pareto import pareto_front
from approxkit.explore.records import MeterInfo, VerdictRecord
from approxkit.explore.space import Space
from approxkit.explore.summary import Interval, Metrics

OBJECTIVES = ("energy", "time")


@dataclass(frozen=True)
class Goal:
    """What the search optimises and the budgets a recommendable version stays within.

    ``objective`` "energy" minimises joules (falling back to time for a time-only meter),
    "time" minimises seconds. ``max_error`` bounds the mean error (None: no bound);
    ``max_failed`` bounds the fraction of failed cases (default 0: none may fail).
    """

    objective: str = "energy"
    max_error: float | None = None
    max_failed: float = 0.0

    def measure(self, m: Metrics) -> str:
        """What ``m``'s cost is measured in: "energy", or "time" (the objective, or no joules
        measured: a time-only meter)."""
        return "energy" if self.objective == "energy" and m.energy_saving is not None else "time"

    def cost(self, m: Metrics) -> float | None:
        """Approximate over exact cost (1 = as costly as exact, lower is better)."""
        if self.objective == "energy" and m.energy_saving is not None:
            return 1.0 - m.energy_saving
        return None if m.speedup is None else 1.0 / m.speedup

    def gain(self, m: Metrics) -> float | None:
        """Exact over approximate cost (> 1 means the version saves)."""
        cost = self.cost(m)
        return None if cost is None or cost <= 0 else 1.0 / cost

    def costlier(self, m: Metrics) -> float | None:
        """The version's gain (< 1) when it clearly costs more than exact (its whole 95 %
        interval on the wrong side, or its point without an interval), else None."""
        if self.objective == "energy" and m.energy_saving is not None:
            iv = m.energy_saving_interval
            worse = iv[1] < 0 if iv is not None else m.energy_saving < 0
        elif m.speedup is not None:
            iv = m.speedup_interval
            worse = iv[1] < 1 if iv is not None else m.speedup < 1
        else:
            return None
        return self.gain(m) if worse else None

    def within_budget(self, m: Metrics) -> bool:
        if m.pct_failed > 100.0 * self.max_failed + 1e-9:
            return False
        if self.max_error is None:
            return True
        return m.mean_error is not None and m.mean_error <= self.max_error

    def to_dict(self) -> dict[str, Any]:
        return {"objective": self.objective, "max_error": self.max_error, "max_failed": self.max_failed}


@dataclass
class VersionResult:
    """One explored version. ``train`` drove the search; ``test`` (when the workload has
    separate train cases) is what the report shows. ``on_front`` and ``recommended`` are
    decided on the train metrics, as ACCEPT does, so the choice is not tuned to its own test."""

    config: Config
    train: Metrics
    test: Metrics | None = None
    verdicts: tuple[VerdictRecord, ...] = ()
    on_front: bool = False
    recommended: bool = False
    notes: tuple[str, ...] = ()  # why this version cannot pay (set by `decide`)

    @property
    def rejected(self) -> bool:
        return any(not v.accepted for v in self.verdicts)

    @property
    def metrics(self) -> Metrics:
        """The numbers to report: test metrics when there are any, else train."""
        return self.test if self.test is not None else self.train

    @property
    def label(self) -> str:
        return str(self.config)

    @property
    def speedup(self) -> float | None:
        return self.metrics.speedup

    @property
    def speedup_interval(self) -> Interval | None:
        return self.metrics.speedup_interval

    @property
    def energy_saving(self) -> float | None:
        return self.metrics.energy_saving

    @property
    def energy_saving_interval(self) -> Interval | None:
        return self.metrics.energy_saving_interval

    @property
    def mean_error(self) -> float | None:
        return self.metrics.mean_error

    @property
    def pct_degraded(self) -> float:
        return self.metrics.pct_degraded

    @property
    def pct_failed(self) -> float:
        return self.metrics.pct_failed

    @property
    def fallbacks(self) -> int:
        return self.metrics.fallbacks


@dataclass
class Study:
    """A finished or interrupted study: settings, provenance, and every version measured."""

    workload: str
    strategy: str
    goal: Goal
    space: Space
    settings: dict[str, Any]
    machine: dict[str, Any]
    meter: MeterInfo
    seed: int
    versions: list[VersionResult] = field(default_factory=list)
    id: int | None = None
    key: str = ""
    created: str = ""
    finished: str | None = None
    resumed: int = 0  # evaluations reused from the store instead of measured
    stopped: str | None = None  # why the search stopped early (its budget), when it did

    @property
    def complete(self) -> bool:
        return self.finished is not None

    @property
    def measure(self) -> str:
        """What the study minimises in fact: its objective, or time where it asked for energy
        but no version has joules (a time-only meter)."""
        if self.goal.objective == "energy" and self.versions and all(
                self.goal.measure(v.train) == "time" for v in self.versions):
            return "time"
        return self.goal.objective

    @property
    def front(self) -> list[VersionResult]:
        return [v for v in self.versions if v.on_front]

    @property
    def recommended(self) -> VersionResult | None:
        return next((v for v in self.versions if v.recommended), None)

    def version(self, config: Config | dict[str, str]) -> VersionResult | None:
        cfg = config if isinstance(config, Config) else Config(config)
        return next((v for v in self.versions if v.config == cfg), None)


def decide(versions: Sequence[VersionResult], goal: Goal, space: Space | None = None) -> None:
    """Set ``notes``, ``on_front`` and ``recommended`` from the train metrics.

    A version's notes say why it cannot pay: a level the space noted before measuring (a
    loop level that skips nothing at the real trip count, a site that never ran), or a level
    that, alone, clearly costs more than exact (a memo whose look-ups cost more than the calls
    they save). The front is over (cost, mean error) among versions no constraint rejected,
    with the exact baseline (cost 1, error 0) as a competitor, so a version that is both
    costlier and worse than exact is not on it. The recommended version is, when the goal has
    an error bound, among versions without notes, not rejected and within the goal's budgets,
    the one with the lowest cost below 1 (ties: lower error); without a bound there is none.
    """
    costly = _costlier_levels(versions, goal)
    scored: list[tuple[float, float, VersionResult]] = []
    for v in versions:
        v.on_front = v.recommended = False
        noted = space.notes_of(v.config) if space is not None else ()
        v.notes = noted + tuple(
            f"{site.rpartition(':')[2]}={knob}: {costly[(site, str(knob))]}"
            for site, knob in v.config.items() if (site, str(knob)) in costly
        )
        cost = goal.cost(v.train)
        if not v.rejected and cost is not None and v.train.mean_error is not None:
            scored.append((cost, v.train.mean_error, v))
    points = [(1.0, 0.0)] + [(cost, error) for cost, error, _ in scored]
    for i in pareto_front(points):
        if i > 0:
            scored[i - 1][2].on_front = True
    if goal.max_error is None:
        return
    saving = [(c, e, v) for c, e, v in scored
              if c < 1.0 and goal.within_budget(v.train) and not v.notes]
    if saving:
        min(saving, key=lambda t: (t[0], t[1]))[2].recommended = True


def _costlier_levels(versions: Sequence[VersionResult], goal: Goal) -> dict[tuple[str, str], str]:
    """(site, level) -> why, for each level whose single-site version clearly costs more."""
    out = {}
    for v in versions:
        if len(v.config) != 1 or v.rejected or v.train.pct_failed > 0:
            continue  # a failing version costs more for its failures: its verdict says enough
        gain = goal.costlier(v.train)
        if gain is None:
            continue
        (site, knob), = v.config.items()
        what = "memo look-ups cost more than the calls they save" if str(knob).startswith("memo") \
            else "costs more than exact"
        out[(site, str(knob))] = f"{what} (alone: {1 / gain:.2f}x exact's {goal.measure(v.train)})"
    return out
