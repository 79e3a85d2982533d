"""Running a study: search the space, measure every version, store it, decide the front.

`explore` is the Python API behind ``approxkit profile``; `load_study` rebuilds a stored study
for ``approxkit report``. Both produce the same `Study` through the same `summarize`/`decide`.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import energy
from approxkit.config import Config
from approxkit.explore.errors import ExploreError
from approxkit.explore.judging import Judge, constraint_name
from approxkit.explore.model import OBJECTIVES, Goal, Study, VersionResult, decide
from approxkit.explore.records import TEST, TRAIN, Evaluation, MeterInfo, VerdictRecord
from approxkit.explore.space import Space, build_space
from approxkit.explore.store import Store, now
from approxkit.explore.strategies import Strategy, get_strategy
from approxkit.explore.summary import summarize
from approxkit.explore.target import load_workload
from approxkit.explore.timing import Timer
from approxkit.knobs import Knob
from approxkit.workload import Workload

REPORT_ON = ("all", "front")


@dataclass(frozen=True)
class ProgressEvent:
    """Sent before (``finished=False``) and after each evaluation of one version on one split."""

    done: int
    total: int
    label: str
    split: str
    finished: bool
    reused: bool = False


Progress = Callable[[ProgressEvent], None]


def explore(
    workload: Workload | str,
    *,
    space: Space | None = None,
    sites: Sequence[str] | None = None,
    levels: Sequence[Knob | str] | None = None,
    strategy: str | Strategy = "grid",
    objective: str = "energy",
    max_error: float | None = None,
    max_failed: float = 0.0,
    meter: energy.Meter | str | None = None,
    repeats: int = 5,
    min_window_s: float = 0.1,
    warmup: bool = True,
    store: Store | str | Path | None = None,
    executor: Executor | None = None,
    progress: Progress | None = None,
    seed: int = 0,
    report_on: str = "all",
) -> Study:
    """Explore the approximate versions of ``workload`` and return the measured `Study`.

    ``workload`` is a `Workload` or its ``"module:attribute"`` (needed by process pools that
    cannot pickle the workload). The space is ``space``, else built from ``sites``/``levels``
    (default: the workload's sites and their own levels). Quality and constraints run in
    ``executor`` when given; timing and energy always run alone in this process. With a
    ``store`` (a `Store` or a path) every evaluation is committed as it completes and a rerun
    with the same arguments resumes. When the workload has separate train cases, the search
    runs on them and the versions (``report_on="all"``, or only the front and the recommended
    one with ``"front"``) are then measured on the test cases for the report.
    A `KeyboardInterrupt` propagates after the last finished evaluation is stored.
    """
    ref = workload if isinstance(workload, str) else None
    wl = load_workload(workload) if isinstance(workload, str) else workload
    if not isinstance(wl, Workload):
        raise ExploreError(f"workload {wl!r} is not an approxkit Workload")
    _check_settings(objective, max_error, max_failed, repeats, min_window_s, report_on)
    space = space if space is not None else build_space(wl, sites, levels)
    search = get_strategy(strategy)
    goal = Goal(objective, max_error, max_failed)
    timer = Timer(resolve_meter(meter), repeats, min_window_s, warmup)
    header = study_header(wl, ref, search, space, goal, timer, seed, report_on)
    db = Store(store) if isinstance(store, str | Path) else store
    explorer = Explorer(
        wl, search, space, goal, header, Judge(wl, ref, executor), timer, Ledger(db, header),
        progress,
    )
    study = explorer.run()
    if db is not None and isinstance(store, str | Path):
        db.close()
    return study


def study_header(
    workload: Workload, ref: str | None, search: Strategy, space: Space, goal: Goal,
    timer: Timer, seed: int, report_on: str,
) -> dict[str, Any]:
    """Everything that defines a study, as stored with it (`study_key` hashes all but the machine)."""
    settings = {
        "goal": goal.to_dict(), "repeats": timer.repeats, "min_window_s": timer.min_window_s,
        "warmup": timer.warmup, "report_on": report_on, "workload_name": workload.name,
        "n_train": len(workload.train_cases), "n_test": len(workload.cases),
        "separate_train": workload.has_separate_train,
        "constraints": [constraint_name(c) for c in workload.constraints],
    }
    return {
        "workload": ref or workload.name, "strategy": search.name, "settings": settings,
        "space": space.to_dict(), "machine": machine(),
        "meter": {"name": timer.meter.name, "description": timer.meter.status().reason}, "seed": seed,
    }


class Ledger:
    """The store side of a study: what earlier runs measured (to resume) and saving what is new.

    Without a store it remembers nothing and saves nothing."""

    def __init__(self, db: Store | None, header: dict[str, Any]) -> None:
        self.db = db
        self.key = study_key(header)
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
        progress: Progress | None = None,
    ) -> None:
        self.workload = workload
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
        self._total = self.search.estimate(self.study.space) * per_split

    def run(self) -> Study:
        """Search, decide the front, measure the chosen versions on the test cases, finish."""
        study = self.study
        self.search.search(study.space, self.evaluate, self.goal)
        decide(study.versions, self.goal)
        if self.workload.has_separate_train:
            chosen = [v for v in study.versions
                      if self.report_on == "all" or v.on_front or v.recommended]
            self._total = self._done + len(chosen)
            for version in chosen:
                self.evaluate(version.config, TEST)
        self._report("done", TEST, finished=True, total=self._done)
        study.finished = self.ledger.finish()
        return study

    def evaluate(self, config: Config, split: str = TRAIN) -> VersionResult:
        """The version ``config`` evaluated on ``split`` (measured at most once per study)."""
        config_key = config.to_json(indent=None)
        known = self._results.get(config_key)
        if known is not None and (split == TRAIN or known.test is not None):
            return known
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
            ))


def load_study(store: Store | str | Path, study_id: int | None = None) -> Study:
    """A stored study (default: the most recent), rebuilt exactly as `explore` returned it."""
    db = store if isinstance(store, Store) else Store(store, create=False)
    try:
        row = db.study(study_id)
        goal = Goal(**row.settings["goal"])
        study = Study(
            workload=row.workload, strategy=row.strategy, goal=goal,
            space=Space.from_dict(row.space), settings=row.settings, machine=row.machine,
            meter=MeterInfo(row.meter["name"]), seed=row.seed, id=row.id, key=row.key,
            created=row.created, finished=row.finished,
        )
        for config_key, verdicts, evaluations in db.versions(row.id):
            train = evaluations.get(TRAIN)
            if train is None:
                continue
            test = evaluations.get(TEST)
            for ev in (train, test):
                if ev is not None and ev.meter.source and not study.meter.source:
                    study.meter = ev.meter
            study.versions.append(VersionResult(
                Config.from_json(config_key),
                summarize(TRAIN, train.outcomes, train.samples, row.seed),
                None if test is None else summarize(TEST, test.outcomes, test.samples, row.seed),
                verdicts,
            ))
        decide(study.versions, goal)
        return study
    finally:
        if not isinstance(store, Store):
            db.close()


def resolve_meter(meter: energy.Meter | str | None) -> energy.Meter:
    """A meter from None / ``"auto"`` (the best available here), a backend name, or itself."""
    if meter is None:
        return energy.auto()
    return energy.get_meter(meter) if isinstance(meter, str) else meter


def machine() -> dict[str, Any]:
    """What the timings were measured on."""
    import psutil

    freq = psutil.cpu_freq()
    return {
        "platform": platform.platform(), "machine": platform.machine(),
        "processor": _cpu_model() or platform.processor(), "cpus": os.cpu_count(),
        "cpu_max_mhz": None if freq is None else freq.max, "python": platform.python_version(),
    }


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.partition(":")[2].strip()
    except OSError:
        pass
    return ""


def study_key(header: dict[str, Any]) -> str:
    """The identity of a study: everything that changes what is measured, not the machine."""
    identity = {k: v for k, v in header.items() if k != "machine"}
    identity["meter"] = header["meter"]["name"]
    return hashlib.sha256(json.dumps(identity, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _check_settings(
    objective: str, max_error: float | None, max_failed: float, repeats: int,
    min_window_s: float, report_on: str,
) -> None:
    if objective not in OBJECTIVES:
        raise ExploreError(f"objective {objective!r} is unknown; allowed: {', '.join(OBJECTIVES)}")
    if max_error is not None and not max_error >= 0:
        raise ExploreError(f"max error {max_error!r} is not allowed; allowed: a number >= 0")
    if not 0 <= max_failed <= 1:
        raise ExploreError(f"max failed {max_failed!r} is not allowed; allowed: a fraction 0..1")
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ExploreError(f"repeats {repeats!r} is not allowed; allowed: an integer >= 1")
    if not min_window_s >= 0:
        raise ExploreError(f"min window {min_window_s!r} s is not allowed; allowed: >= 0")
    if report_on not in REPORT_ON:
        raise ExploreError(f"report_on {report_on!r} is unknown; allowed: {', '.join(REPORT_ON)}")
