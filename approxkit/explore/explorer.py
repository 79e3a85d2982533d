"""The explorer's driver: one study being run, version by version.

The strategy proposes versions; the `Explorer` evaluates each once per split (reused from the
store when an earlier run measured it, else judged, timed and saved through its `Ledger`),
summarises it into the `Study` and reports progress. `approxkit.explore.study.explore` builds
one from its arguments.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from approxkit.config import Config
from approxkit.explore.judging import Judge
from approxkit.explore.model import Goal, Study, VersionResult, decide
from approxkit.explore.plan import Budget
from approxkit.explore.records import TEST, TRAIN, Evaluation, MeterInfo, VerdictRecord
from approxkit.explore.space import Space
from approxkit.explore.store import Store, now
from approxkit.explore.strategies import Strategy
from approxkit.explore.summary import summarize
from approxkit.explore.timing import Timer
from approxkit.workload import Workload


@dataclass(frozen=True)
class ProgressEvent:
    """Sent before (``finished=False``) and after each evaluation of one version on one split.
    ``bound``: ``total`` is only an upper bound (a search that may finish sooner, such as
    greedy, until the test cases start); else it is the number of evaluations planned."""

    done: int
    total: int
    label: str
    split: str
    finished: bool
    reused: bool = False
    bound: bool = False


Progress = Callable[[ProgressEvent], None]


class BudgetSpent(Exception):
    """Raised inside a search when its budget (versions or seconds) is spent."""


class Ledger:
    """The store side of a study: what earlier runs measured (to resume) and saving what is new.

    Without a store it remembers nothing and saves nothing."""

    def __init__(self, db: Store | None, key: str, header: dict[str, Any]) -> None:
        self.db = db
        self.key = key
        self.study_id = db.open_study(self.key, header) if db is not None else None
        self._evaluations: dict[str, dict[str, Evaluation]] = {}
        self._verdicts: dict[str, tuple[VerdictRecord, ...]] = {}
        if db is not None and self.study_id is not None:
            for config_key, verdicts, evaluations in db.versions(self.study_id):
                self._evaluations[config_key] = evaluations
                self._verdicts[config_key] = verdicts

    @property
    def created(self) -> str:
        """When the stored study began (now, without a store)."""
        if self.db is None or self.study_id is None:
            return now()
        return self.db.study(self.study_id).created

    def stored(self, config_key: str, split: str) -> Evaluation | None:
        return self._evaluations.get(config_key, {}).get(split)

    def verdicts(self, config_key: str) -> tuple[VerdictRecord, ...] | None:
        return self._verdicts.get(config_key)

    def save(self, config_key: str, evaluation: Evaluation,
             verdicts: tuple[VerdictRecord, ...] | None) -> None:
        if self.db is not None and self.study_id is not None:
            self.db.save(self.study_id, config_key, evaluation, verdicts)

    def finish(self) -> str | None:
        """Mark the study finished; when it was."""
        if self.db is None or self.study_id is None:
            return None
        self.db.finish_study(self.study_id)
        return self.db.study(self.study_id).finished


class Explorer:
    """One study being run: the strategy proposes versions; each is evaluated once per split
    (reused from the store when an earlier run measured it, else judged, timed and saved),
    summarised into the `Study`, and reported to ``progress``."""

    def __init__(
        self, workload: Workload, search: Strategy, space: Space, goal: Goal,
        header: dict[str, Any], judge: Judge, timer: Timer, ledger: Ledger,
        progress: Progress | None = None, budget: Budget | None = None,
    ) -> None:
        self.workload = workload
        self.budget = budget
        self._started = time.perf_counter()
        self.search = search
        self.goal = goal
        settings = header["settings"]
        self.report_on: str = settings["report_on"]
        self.judge = judge
        self.timer = timer
        self.ledger = ledger
        self.progress = progress
        self.study = Study(
            workload=header["workload"], strategy=search.name, goal=goal,
            space=space, settings=settings, machine=header["machine"],
            meter=MeterInfo(timer.meter.name), seed=header["seed"], id=ledger.study_id,
            key=ledger.key, created=ledger.created,
        )
        self._results: dict[str, VersionResult] = {}
        per_split = 2 if workload.has_separate_train and self.report_on == "all" else 1
        self._done = 0
        planned = self.search.estimate(self.study.space)
        if budget is not None and budget.versions is not None:  # the search stops there
            planned = min(planned, budget.versions)
        self._total = planned * per_split
        self._bound = not getattr(search, "exhaustive", False)  # see `Strategy.estimate`

    def run(self) -> Study:
        """Search, decide the front, measure the chosen versions on the test cases, finish."""
        study = self.study
        self._started = time.perf_counter()
        try:
            self.search.search(study.space, self.evaluate, self.goal)
        except BudgetSpent as spent:
            study.stopped = str(spent)
        decide(study.versions, self.goal, study.space)
        if self.workload.has_separate_train:
            chosen = [v for v in study.versions
                      if self.report_on == "all" or v.on_front or v.recommended]
            self._total, self._bound = self._done + len(chosen), False
            for version in chosen:
                self.evaluate(version.config, TEST)
        self._bound = False
        self._report("done", TEST, finished=True, total=self._done)
        study.finished = self.ledger.finish()
        return study

    def evaluate(self, config: Config, split: str = TRAIN) -> VersionResult:
        """The version ``config`` evaluated on ``split`` (measured at most once per study)."""
        config_key = config.to_json(indent=None)
        known = self._results.get(config_key)
        if known is not None and (split == TRAIN or known.test is not None):
            return known
        if known is None and split == TRAIN:
            self._check_budget()
        label = str(config)
        reuse = self.ledger.stored(config_key, split)
        verdicts = known.verdicts if known is not None else self.ledger.verdicts(config_key)
        self._report(label, split, finished=False, reused=reuse is not None)
        if reuse is not None:
            evaluation = reuse
            self.study.resumed += 1
        else:
            evaluation, fresh = self.measure(config, split, with_constraints=verdicts is None)
            self.ledger.save(config_key, evaluation, fresh)
            verdicts = verdicts if fresh is None else fresh
        known = self._record(config_key, config, evaluation, verdicts or ())
        self._done += 1
        self._total = max(self._total, self._done)
        self._report(label, split, finished=True, reused=reuse is not None)
        return known

    def _check_budget(self) -> None:
        """Raise `BudgetSpent` when the search may not measure another version."""
        budget = self.budget
        if budget is None:
            return
        if budget.versions is not None and len(self._results) >= budget.versions:
            raise BudgetSpent(f"the search stopped at its budget of {budget}")
        if budget.seconds is not None and time.perf_counter() - self._started >= budget.seconds:
            raise BudgetSpent(
                f"the search stopped at its budget of {budget} after {len(self._results)} versions"
            )

    def measure(self, config: Config, split: str, with_constraints: bool
                ) -> tuple[Evaluation, tuple[VerdictRecord, ...] | None]:
        """Judge ``config`` on ``split`` (and its constraints when asked), then time the cases
        that ran: the evaluation, and the new verdicts (None when not asked)."""
        outcomes, verdicts = self.judge.judge(config, split, with_constraints=with_constraints)
        timed = [o.index for o in outcomes if o.error is not None]
        samples, info = self.timer.time(self.workload, config, split, timed)
        evaluation = Evaluation(split, tuple(outcomes), tuple(samples), info)
        return evaluation, tuple(verdicts) if with_constraints else None

    def _record(self, config_key: str, config: Config, evaluation: Evaluation,
                verdicts: tuple[VerdictRecord, ...]) -> VersionResult:
        """Summarise an evaluation into the study: a new version, or a version's test metrics."""
        study = self.study
        if evaluation.meter.source and not study.meter.source:
            study.meter = evaluation.meter
        metrics = summarize(evaluation.split, evaluation.outcomes, evaluation.samples, study.seed)
        known = self._results.get(config_key)
        if known is None:
            known = self._results[config_key] = VersionResult(config, metrics, None, verdicts)
            study.versions.append(known)
        else:
            known.test = metrics
        return known

    def _report(self, label: str, split: str, *, finished: bool, reused: bool = False,
                total: int | None = None) -> None:
        if self.progress:
            self.progress(ProgressEvent(
                self._done, self._total if total is None else total, label, split, finished, reused,
                self._bound,
            ))
