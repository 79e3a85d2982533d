"""Running a study: search the space, measure every version, store it, decide the front.

`explore` is the Python API behind ``approxkit profile``; `load_study` rebuilds a stored study
for ``approxkit report``. Both produce the same `Study` through the same `summarize`/`decide`.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
from collections.abc import Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import energy
from approxkit.config import Config
from approxkit.explore.errors import ExploreError
from approxkit.explore.explorer import Explorer, Ledger, Progress
from approxkit.explore.judging import Judge, constraint_name
from approxkit.explore.model import OBJECTIVES, Goal, Study, VersionResult, decide
from approxkit.explore.plan import Budget, plan_study
from approxkit.explore.records import TEST, TRAIN, MeterInfo
from approxkit.explore.space import Space, build_space
from approxkit.explore.store import Store
from approxkit.explore.strategies import Strategy, get_strategy
from approxkit.explore.summary import summarize
from approxkit.explore.target import load_workload
from approxkit.explore.timing import Timer
from approxkit.knobs import Knob
from approxkit.workload import Workload

REPORT_ON = ("all", "front")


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
    budget: Budget | str | None = None,
    min_share: float | None = None,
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
    ``strategy="auto"`` first measures the exact run's hotspots, notes the levels that
    cannot pay and picks grid or greedy to fit ``budget`` (versions, or a time such as
    ``"15m"``; enforced while searching when given); ``min_share`` also leaves out the sites
    below that share of the time (see `approxkit.explore.plan`).
    A `KeyboardInterrupt` propagates after the last finished evaluation is stored.
    """
    ref = workload if isinstance(workload, str) else None
    wl = load_workload(workload) if isinstance(workload, str) else workload
    if not isinstance(wl, Workload):
        raise ExploreError(f"workload {wl!r} is not an approxkit Workload")
    check_settings(objective, max_error, max_failed, repeats, min_window_s, report_on)
    space = space if space is not None else build_space(wl, sites, levels)
    timer = Timer(resolve_meter(meter), repeats, min_window_s, warmup)
    limit = Budget.parse(budget) if isinstance(budget, str) else budget
    if strategy == "auto" or min_share is not None:
        plan = plan_study(wl, space, meter=timer.meter, strategy=strategy, budget=limit,
                          min_share=min_share, repeats=repeats, min_window_s=min_window_s,
                          report_on=report_on)
        space, search, limit = plan.space, plan.strategy, plan.budget
    else:
        search = get_strategy(strategy)
    goal = Goal(objective, wl.max_error if max_error is None else max_error, max_failed)
    header = study_header(wl, ref, search, space, goal, timer, seed, report_on)
    db = Store(store) if isinstance(store, str | Path) else store
    explorer = Explorer(
        wl, search, space, goal, header, Judge(wl, ref, executor), timer, Ledger(db, study_key(header), header),
        progress, limit,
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
        decide(study.versions, goal, study.space)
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


def check_settings(
    objective: str, max_error: float | None, max_failed: float, repeats: int,
    min_window_s: float, report_on: str,
) -> None:
    if objective not in OBJECTIVES:
        raise ExploreError(f"objective {objective!r} is unknown; allowed: {', '.join(OBJECTIVES)}")
    if max_error is not None and not 0 <= max_error < float("inf"):
        raise ExploreError(f"max error {max_error!r} is not allowed; allowed: a finite number >= 0")
    if not 0 <= max_failed <= 1:
        raise ExploreError(f"max failed {max_failed!r} is not allowed; allowed: a fraction 0..1")
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ExploreError(f"repeats {repeats!r} is not allowed; allowed: an integer >= 1")
    if not min_window_s >= 0:
        raise ExploreError(f"min window {min_window_s!r} s is not allowed; allowed: >= 0")
    if report_on not in REPORT_ON:
        raise ExploreError(f"report_on {report_on!r} is unknown; allowed: {', '.join(REPORT_ON)}")
