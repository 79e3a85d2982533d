"""Fleet safety: does an approximation make robots collide that the exact plans keep apart?

`verify` plans every scenario exactly and under the config, finds every conflict of both, and
separates the conflicts the approximation *induced* (absent from the exact plans) from those the
exact plans already have. A config is rejected when it induces any conflict, and also when a
robot cannot be planned under it at all (a plan that does not exist cannot be certified safe;
the report lists these failures separately). With k colliding
scenarios out of n, the report also gives the exact (Clopper-Pearson) one-sided 95 % upper
bound on the per-scenario collision probability: with k = 0 it is 1 - 0.05^(1/n), the "rule of
three" ~3/n, the strongest claim n clean scenarios support.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field, replace
from typing import Any

from scipy.special import betaincinv  # beta's quantile; scipy.stats would add ~0.5 s to startup

import approxkit as ak
from robotics.errors import NoPathError, OptionError
from robotics.fleets.conflicts import Conflict, has_conflicts
from robotics.fleets.fleet import FleetPlan, Scenario, plan_fleet
from robotics.fleets.scenarios import FLEET_SIZES, MAX_DRAWS, family_range
from robotics.wording import plural

CONFIDENCE = 0.95
#: ``progress(done, total)``: scenarios verified so far, of how many (called as shards finish).
Progress = Callable[[int, int], None]
DEFAULT_SHARD = 256  # scenarios per task: ~50 ms of work, amortising a Dask task (docs/scaling.md)


@dataclass(frozen=True)
class ScenarioConflict:
    """A conflict in a named scenario."""

    scenario: str
    conflict: Conflict

    def to_dict(self) -> dict[str, Any]:
        c = self.conflict
        return {"scenario": self.scenario, "kind": c.kind, "robots": list(c.robots), "t": c.t,
                "cells": [list(cell) for cell in c.cells]}

    def __str__(self) -> str:
        return f"{self.scenario}: {self.conflict}"


@dataclass(frozen=True)
class ScenarioVerdict:
    """One scenario's outcome: induced and baseline conflicts, and robots that lost their path."""

    scenario: str
    induced: tuple[Conflict, ...]
    baseline: tuple[Conflict, ...]
    failed: tuple[str, ...] = ()  # planning under the config raised (e.g. NoPathError)


@dataclass(frozen=True)
class SafetyReport:
    """The verdict on one config over a set of scenarios (see the module docstring)."""

    accepted: bool
    conflicts: tuple[ScenarioConflict, ...]  # approximation-induced
    n_scenarios: int
    collision_rate_upper95: float
    baseline_conflicts: tuple[ScenarioConflict, ...] = ()
    n_colliding: int = 0
    failures: tuple[tuple[str, str], ...] = ()  # (scenario, error) for plans that failed
    config: str = ""
    kinds: tuple[str, ...] = ("vertex", "swap")
    details: tuple[ScenarioVerdict, ...] = field(default=(), repr=False, compare=False)
    # for a drawn family (`verify_family`): scenarios asked for, and draws made to keep them
    requested: int | None = None
    drawn: int | None = None

    @property
    def collision_rate(self) -> float:
        return self.n_colliding / self.n_scenarios if self.n_scenarios else 0.0

    def to_dict(self, max_conflicts: int | None = 50) -> dict[str, Any]:
        """JSON-able; ``max_conflicts`` caps the conflicts listed (the counts stay complete)."""
        cap = slice(None, max_conflicts)
        return {
            "accepted": self.accepted,
            "summary": self.summary(),
            "config": self.config,
            "n_scenarios": self.n_scenarios,
            "n_colliding": self.n_colliding,
            "collision_rate": self.collision_rate,
            "collision_rate_upper95": self.collision_rate_upper95,
            "n_conflicts": len(self.conflicts),
            "conflicts": [c.to_dict() for c in self.conflicts[cap]],
            "n_baseline_conflicts": len(self.baseline_conflicts),
            "baseline_conflicts": [c.to_dict() for c in self.baseline_conflicts[cap]],
            "failures": [{"scenario": s, "error": e} for s, e in self.failures[cap]],
            "kinds": list(self.kinds),
            "requested": self.requested,
            "drawn": self.drawn,
            "drawing": self.drawing(),
        }

    def drawing(self) -> str:
        """How a drawn family came to have its scenarios ('' for scenarios given as they are)."""
        if self.requested is None or self.drawn is None:
            return ""
        text = f"asked for {plural(self.requested, 'scenario')}"
        replaced = self.drawn - self.n_scenarios
        if not replaced:
            return text + ", all kept: their exact plans are collision-free"
        text += (f"; drew {self.drawn:,} and kept the {self.n_scenarios:,} whose exact plans are "
                 f"collision-free: {plural(replaced, 'draw')} already collided when planned "
                 "exactly, and only collisions the approximation adds are counted")
        if self.n_scenarios < self.requested:
            left = self.requested - self.n_scenarios
            text += (f". {plural(left, 'scenario')} left out, with no collision-free draw in "
                     f"{MAX_DRAWS} tries (smaller fleets, --robots, keep more)")
        return text

    def summary(self) -> str:
        verdict = "accepted" if self.accepted else "REJECTED"
        head = (f"{verdict}: {self.n_colliding} of {plural(self.n_scenarios, 'scenario')} "
                f"{'collides' if self.n_colliding == 1 else 'collide'} under the approximation "
                f"({plural(len(self.conflicts), 'induced conflict')}); collision probability "
                f"<= {self.collision_rate_upper95:.3%} at {CONFIDENCE:.0%} confidence")
        if self.failures:
            head += (f"; {plural(len(self.failures), 'scenario')} could not be planned under it")
        if self.baseline_conflicts:
            head += (f"; the exact plans already have "
                     f"{plural(len(self.baseline_conflicts), 'conflict')}")
        return head


def collision_upper_bound(k: int, n: int, confidence: float = CONFIDENCE) -> float:
    """Exact one-sided upper confidence bound on a binomial probability (Clopper-Pearson)."""
    if n <= 0:
        return 1.0
    if k >= n:
        return 1.0
    return float(betaincinv(k + 1, n - k, confidence))  # = scipy.stats.beta.ppf(confidence, ...)


def _key(c: Conflict) -> tuple[Any, ...]:
    return (c.kind, c.robots, c.t, c.cells)


def verify_scenario(config: ak.Config, scenario: Scenario, *, kinds: Sequence[str] = ("vertex", "swap"),
                    clearance: int = 0, variant: str = "tuned") -> ScenarioVerdict:
    """Plan one scenario exactly and under ``config``; split the conflicts (module docstring)."""
    with ak.exact():
        exact = plan_fleet(scenario.grid, scenario.robots, variant=variant)
    baseline = _conflicts(exact, kinds, clearance)
    try:
        approx = plan_fleet(scenario.grid, scenario.robots, config=config, variant=variant)
    except NoPathError as exc:
        return ScenarioVerdict(scenario.name, (), baseline, failed=(str(exc),))
    known = {_key(c) for c in baseline}
    induced = tuple(c for c in _conflicts(approx, kinds, clearance) if _key(c) not in known)
    return ScenarioVerdict(scenario.name, induced, baseline)


def _conflicts(plan: FleetPlan, kinds: Sequence[str], clearance: int) -> tuple[Conflict, ...]:
    """Every conflict of a plan; the cheap existence check first, as most plans have none."""
    if not has_conflicts(plan.paths, kinds=kinds, clearance=clearance, at_goal=plan.at_goal):
        return ()
    return tuple(plan.conflicts(kinds, clearance))


def verify_shard(config_json: str, scenarios: Sequence[Scenario], kinds: Sequence[str],
                 clearance: int, variant: str) -> list[ScenarioVerdict]:
    """One task's worth of `verify_scenario` (the config travels as JSON)."""
    config = ak.Config.from_json(config_json)
    return [verify_scenario(config, s, kinds=kinds, clearance=clearance, variant=variant)
            for s in scenarios]


def verify_packed(config_json: str, packed: bytes, kinds: Sequence[str], clearance: int,
                  variant: str) -> bytes:
    """`verify_shard` as an executor task: pickled scenarios in, pickled verdicts out.

    Shards travel as bytes because Dask's ``submit`` walks every object of a task's arguments
    (about 0.1 ms of client CPU per scenario, measured: 25 ms per shard of 256 against 3 ms as
    bytes); bytes pass through untouched, and a process pool pickles them for free.
    """
    verdicts = verify_shard(config_json, pickle.loads(packed), kinds, clearance, variant)
    return pickle.dumps(verdicts, protocol=pickle.HIGHEST_PROTOCOL)


def shards(items: Sequence[Any], size: int) -> Iterator[Sequence[Any]]:
    for start in range(0, len(items), size):
        yield items[start:start + size]


def verify(config: ak.Config | dict[str, str], scenarios: Iterable[Scenario], *,
           kinds: Sequence[str] = ("vertex", "swap"), clearance: int = 0, variant: str = "tuned",
           executor: Executor | None = None, shard_size: int = DEFAULT_SHARD,
           progress: Progress | None = None) -> SafetyReport:
    """The fleet-safety verdict on ``config`` over ``scenarios`` (see the module docstring).

    With an ``executor`` (any `concurrent.futures.Executor`) the scenarios are checked in
    shards of ``shard_size`` in parallel; the verdict does not depend on how they are split.
    ``progress(done, total)`` is called as scenarios are verified (serially: each one).
    """
    cfg = config if isinstance(config, ak.Config) else ak.Config(config)
    cfg.validate()
    scenario_list = list(scenarios)
    kinds = tuple(kinds)
    if executor is None:
        verdicts = []
        for scenario in scenario_list:
            verdicts.append(verify_scenario(cfg, scenario, kinds=kinds, clearance=clearance,
                                            variant=variant))
            if progress is not None:
                progress(len(verdicts), len(scenario_list))
    else:
        tasks = {executor.submit(verify_packed, cfg.to_json(),
                                 pickle.dumps(shard, protocol=pickle.HIGHEST_PROTOCOL), kinds,
                                 clearance, variant): len(shard)
                 for shard in shards(scenario_list, shard_size)}
        _report_progress(tasks, len(scenario_list), progress)
        verdicts = [v for f in tasks for v in pickle.loads(f.result())]
    return report_of(cfg, verdicts, kinds)


def _report_progress(tasks: dict[Any, int], total: int, progress: Progress | None) -> None:
    """Call ``progress`` as the futures (each worth its count of scenarios) complete."""
    if progress is None:
        return
    done = 0
    for future in as_completed(tasks):
        done += tasks[future]
        progress(done, total)


def verify_range(config_json: str, scene: str, start: int, stop: int, robots: Sequence[int],
                 seed: int, exact_safe: bool, kinds: Sequence[str], clearance: int,
                 variant: str) -> bytes:
    """One task of `verify_family`: draw scenarios ``start..stop-1`` here, then verify them.
    Returns the pickled ``(verdicts, draws made)``."""
    drawn = family_range(scene, start, stop, robots=robots, seed=seed, exact_safe=exact_safe)
    verdicts = verify_shard(config_json, drawn.scenarios, kinds, clearance, variant)
    return pickle.dumps((verdicts, drawn.drawn), protocol=pickle.HIGHEST_PROTOCOL)


def verify_family(config: ak.Config | dict[str, str], scene: str, n: int, *,
                  robots: Sequence[int] | None = None, seed: int = 0, exact_safe: bool = True,
                  kinds: Sequence[str] = ("vertex", "swap"), clearance: int = 0,
                  variant: str = "tuned", executor: Executor | None = None,
                  shard_size: int = DEFAULT_SHARD, progress: Progress | None = None) -> SafetyReport:
    """`verify` over ``family(scene, n, ...)`` with each shard of scenarios drawn where it is
    verified (on the workers), so 10^5-10^6 scenarios cost the client nothing but the results.
    The report counts the scenarios actually drawn and run (an index whose every draw already
    conflicts exactly is left out; `SafetyReport.drawing` says how many were drawn and kept),
    and is the same however the work is split. ``progress(done, total)`` counts scenario
    indices as their shards finish."""
    cfg = config if isinstance(config, ak.Config) else ak.Config(config)
    cfg.validate()
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise OptionError(f"number of scenarios {n!r} is not allowed; allowed: an integer >= 0")
    sizes = tuple(FLEET_SIZES.get(scene, ()) if robots is None else robots)
    tasks = [(cfg.to_json(), scene, a, min(a + shard_size, n), sizes, seed, exact_safe,
              tuple(kinds), clearance, variant) for a in range(0, n, shard_size)]
    if executor is None:
        results = []
        for task in tasks:
            results.append(verify_range(*task))
            if progress is not None:
                progress(task[3], n)
    else:
        futures = {executor.submit(verify_range, *task): task[3] - task[2] for task in tasks}
        _report_progress(futures, n, progress)
        results = [f.result() for f in futures]
    unpacked = [pickle.loads(packed) for packed in results]
    report = report_of(cfg, [v for verdicts, _ in unpacked for v in verdicts], kinds)
    if not exact_safe:
        return report
    return replace(report, requested=n, drawn=sum(drawn for _, drawn in unpacked))


def report_of(config: ak.Config, verdicts: Sequence[ScenarioVerdict],
              kinds: Sequence[str] = ("vertex", "swap")) -> SafetyReport:
    """Combine per-scenario verdicts into a `SafetyReport`."""
    induced = tuple(ScenarioConflict(v.scenario, c) for v in verdicts for c in v.induced)
    baseline = tuple(ScenarioConflict(v.scenario, c) for v in verdicts for c in v.baseline)
    failures = tuple((v.scenario, e) for v in verdicts for e in v.failed)
    colliding = sum(1 for v in verdicts if v.induced)
    n = len(verdicts)
    return SafetyReport(
        accepted=not induced and not failures,
        conflicts=induced,
        n_scenarios=n,
        collision_rate_upper95=collision_upper_bound(colliding, n),
        baseline_conflicts=baseline,
        n_colliding=colliding,
        failures=failures,
        config=str(config),
        kinds=tuple(kinds),
        details=tuple(verdicts),
    )


class FleetSafety:
    """`verify` as an approxkit workload constraint: ``FleetSafety(scenarios)(config)`` is an
    ``ak.Verdict`` whose evidence is the report as a dict."""

    def __init__(self, scenarios: Iterable[Scenario], *, kinds: Sequence[str] = ("vertex", "swap"),
                 clearance: int = 0, variant: str = "tuned", executor: Executor | None = None) -> None:
        self.scenarios = tuple(scenarios)
        self.kinds = tuple(kinds)
        self.clearance = clearance
        self.variant = variant
        self.executor = executor
        self.__name__ = "FleetSafety"

    def report(self, config: ak.Config, executor: Executor | None = None,
               progress: Progress | None = None) -> SafetyReport:
        return verify(config, self.scenarios, kinds=self.kinds, clearance=self.clearance,
                      variant=self.variant, executor=executor or self.executor, progress=progress)

    def __call__(self, config: ak.Config) -> ak.Verdict:
        return self._verdict(self.report(config))

    # approxkit's ShardedConstraint protocol: the explorer's Judge runs the shards on its workers

    def shards(self, n: int) -> list[range]:
        """About ``n`` consecutive ranges of scenario indices (at least one scenario each)."""
        size = max(1, -(-len(self.scenarios) // max(1, n)))
        return [range(a, min(a + size, len(self.scenarios))) for a in range(0, len(self.scenarios), size)]

    def check_shard(self, config: ak.Config, shard: range) -> list[ScenarioVerdict]:
        """The per-scenario verdicts of one shard (run on a worker)."""
        return verify_shard(config.to_json(), self.scenarios[shard.start:shard.stop], self.kinds,
                            self.clearance, self.variant)

    def combine(self, config: ak.Config, results: Sequence[Sequence[ScenarioVerdict]]) -> ak.Verdict:
        """The verdict from the shards' results in shard order: the same as ``self(config)``."""
        return self._verdict(report_of(config.validate(), [v for r in results for v in r], self.kinds))

    @staticmethod
    def _verdict(report: SafetyReport) -> ak.Verdict:
        return ak.Verdict(report.accepted, report.to_dict(max_conflicts=20))
