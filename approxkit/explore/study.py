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
from approxkit.explore.measure import Judge, constraint_name, time_version
from approxkit.explore.model import OBJECTIVES, Goal, Study, VersionResult, decide
from approxkit.explore.records import TEST, TRAIN, Evaluation, MeterInfo
from approxkit.explore.space import Space, build_space
from approxkit.explore.store import Store, now
from approxkit.explore.strategies import Strategy, get_strategy
from approxkit.explore.summary import summarize
from approxkit.explore.target import load_workload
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
    the_meter = resolve_meter(meter)
    settings = {
        "goal": goal.to_dict(), "repeats": repeats, "min_window_s": min_window_s,
        "warmup": warmup, "report_on": report_on, "workload_name": wl.name,
        "n_train": len(wl.train_cases), "n_test": len(wl.cases),
        "separate_train": wl.has_separate_train,
        "constraints": [constraint_name(c) for c in wl.constraints],
    }
    header: dict[str, Any] = {
        "workload": ref or wl.name, "strategy": search.name, "settings": settings,
        "space": space.to_dict(), "machine": machine(),
        "meter": {"name": the_meter.name, "description": the_meter.status().reason}, "seed": seed,
    }
    key = study_key(header)
    db = Store(store) if isinstance(store, str | Path) else store
    study_id = db.open_study(key, header) if db is not None else None
    prior = db.versions(study_id) if db is not None and study_id is not None else []
    stored = {config_key: evaluations for config_key, _, evaluations in prior}
    stored_verdicts = {config_key: verdicts for config_key, verdicts, _ in prior}
    study = Study(
        workload=header["workload"], strategy=search.name, goal=goal, space=space,
        settings=settings, machine=header["machine"], meter=MeterInfo(the_meter.name), seed=seed,
        id=study_id, key=key,
        created=db.study(study_id).created if db is not None and study_id is not None else now(),
    )
    judge = Judge(wl, ref, executor)
    results: dict[str, VersionResult] = {}
    per_split = 2 if wl.has_separate_train and report_on == "all" else 1
    counter = {"done": 0, "total": search.estimate(space) * per_split}

    def evaluate(config: Config, split: str = TRAIN) -> VersionResult:
        config_key = config.to_json(indent=None)
        known = results.get(config_key)
        if known is not None and (split == TRAIN or known.test is not None):
            return known
        label = str(config)
        reuse = stored.get(config_key, {}).get(split)
        verdicts = known.verdicts if known is not None else stored_verdicts.get(config_key)
        if progress:
            progress(ProgressEvent(counter["done"], counter["total"], label, split, False, reuse is not None))
        if reuse is not None:
            evaluation = reuse
            study.resumed += 1
        else:
            outcomes, new_verdicts = judge.judge(config, split, with_constraints=verdicts is None)
            timed = [o.index for o in outcomes if o.error is not None]
            samples, info = time_version(
                wl, config, split, timed, meter=the_meter, repeats=repeats,
                min_window_s=min_window_s, warmup=warmup,
            )
            evaluation = Evaluation(split, tuple(outcomes), tuple(samples), info)
            fresh = tuple(new_verdicts) if verdicts is None else None
            verdicts = verdicts if fresh is None else fresh
            if db is not None and study_id is not None:
                db.save(study_id, config_key, evaluation, fresh)
        if evaluation.meter.source and not study.meter.source:
            study.meter = evaluation.meter
        metrics = summarize(split, evaluation.outcomes, evaluation.samples, seed)
        if known is None:
            known = results[config_key] = VersionResult(config, metrics, None, verdicts or ())
            study.versions.append(known)
        else:
            known.test = metrics
        counter["done"] += 1
        counter["total"] = max(counter["total"], counter["done"])
        if progress:
            progress(ProgressEvent(counter["done"], counter["total"], label, split, True, reuse is not None))
        return known

    search.search(space, evaluate, goal)
    decide(study.versions, goal)
    if wl.has_separate_train:
        chosen = [v for v in study.versions if report_on == "all" or v.on_front or v.recommended]
        counter["total"] = counter["done"] + len(chosen)
        for version in chosen:
            evaluate(version.config, TEST)
    if progress:
        progress(ProgressEvent(counter["done"], counter["done"], "done", TEST, True))
    if db is not None and study_id is not None:
        db.finish_study(study_id)
        study.finished = db.study(study_id).finished
        if isinstance(store, str | Path):
            db.close()
    return study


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
