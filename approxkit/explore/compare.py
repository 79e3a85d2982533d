"""Two stored studies side by side (``approxkit compare``): versions matched by config and
split, with the differences of speedup and energy saving and their 95 % intervals.

The two studies were measured independently (before/after a code change, two machines), so a
difference's interval is a percentile bootstrap that resamples each study's repeat sweeps on
its own and recomputes ``B - A``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from approxkit.explore.errors import ExploreError
from approxkit.explore.records import Evaluation
from approxkit.explore.store import Store, StudyRow
from approxkit.explore.summary import (
    CONFIDENCE,
    N_RESAMPLES,
    Interval,
    Metrics,
    paired,
    ratio_statistic,
    summarize,
)


@dataclass(frozen=True)
class Delta:
    """``b - a`` of one number, with its 95 % interval when both sides have repeats."""

    a: float | None
    b: float | None
    delta: float | None
    interval: Interval | None


@dataclass(frozen=True)
class Match:
    """One config measured on the same split in both studies."""

    config: str
    split: str
    speedup: Delta
    energy_saving: Delta
    mean_error: Delta
    a: Metrics
    b: Metrics


@dataclass(frozen=True)
class Comparison:
    a: StudyRow
    b: StudyRow
    matches: tuple[Match, ...]
    only_a: tuple[str, ...]
    only_b: tuple[str, ...]
    warnings: tuple[str, ...]


def compare_stores(path_a: str | Path, path_b: str | Path, study_a: int | None = None,
                   study_b: int | None = None, seed: int = 0) -> Comparison:
    """Compare study ``study_a`` of store ``path_a`` (default: its latest) with ``study_b``."""
    with Store(path_a, create=False) as store_a, Store(path_b, create=False) as store_b:
        row_a, row_b = store_a.study(study_a), store_b.study(study_b)
        versions_a = {c: ev for c, _, ev in store_a.versions(row_a.id)}
        versions_b = {c: ev for c, _, ev in store_b.versions(row_b.id)}
    matches = []
    rng = np.random.default_rng(seed)
    for config in versions_a:
        if config not in versions_b:
            continue
        for split in ("train", "test"):
            ev_a, ev_b = versions_a[config].get(split), versions_b[config].get(split)
            if ev_a is not None and ev_b is not None:
                matches.append(_match(config, split, ev_a, ev_b, rng, seed))
    if not matches and versions_a and versions_b:
        raise ExploreError(
            f"studies {row_a.id} of {str(path_a)!r} and {row_b.id} of {str(path_b)!r} share no "
            "version; compare studies of the same workload and levels"
        )
    warnings = []
    if row_a.workload != row_b.workload:
        warnings.append(f"different workloads: {row_a.workload!r} and {row_b.workload!r}")
    for key in ("n_train", "n_test", "repeats", "min_window_s"):
        if row_a.settings.get(key) != row_b.settings.get(key):
            warnings.append(f"different {key}: {row_a.settings.get(key)} and {row_b.settings.get(key)}")
    for name, row in (("A", row_a), ("B", row_b)):
        if row.finished is None:
            warnings.append(f"study {name} ({row.id}) is incomplete: it was interrupted or is "
                            "still running; rerun its profile command to finish it")
    if row_a.meter.get("name") != row_b.meter.get("name"):
        warnings.append(f"different meters: {row_a.meter.get('name')} and {row_b.meter.get('name')}")
    return Comparison(
        row_a, row_b, tuple(matches),
        tuple(c for c in versions_a if c not in versions_b),
        tuple(c for c in versions_b if c not in versions_a), tuple(warnings),
    )


def _match(config: str, split: str, a: Evaluation, b: Evaluation, rng: np.random.Generator,
           seed: int) -> Match:
    ma = summarize(split, a.outcomes, a.samples, seed)
    mb = summarize(split, b.outcomes, b.samples, seed)
    error = Delta(ma.mean_error, mb.mean_error, _minus(mb.mean_error, ma.mean_error), None)
    return Match(
        config, split,
        _delta(ma.speedup, mb.speedup, a, b, "seconds", False, rng),
        _delta(ma.energy_saving, mb.energy_saving, a, b, "joules", True, rng),
        error, ma, mb,
    )


def _minus(b: float | None, a: float | None) -> float | None:
    return None if a is None or b is None else b - a


def _delta(va: float | None, vb: float | None, a: Evaluation, b: Evaluation, field: str,
           saving: bool, rng: np.random.Generator) -> Delta:
    delta = _minus(vb, va)
    pa, pb = paired(a.samples, field), paired(b.samples, field)
    if delta is None or pa is None or pb is None or pa[0].shape[1] < 2 or pb[0].shape[1] < 2:
        return Delta(va, vb, delta, None)
    stat_a, stat_b = ratio_statistic(*pa, saving), ratio_statistic(*pb, saving)
    ra, rb = pa[0].shape[1], pb[0].shape[1]
    draws = stat_b(rng.integers(0, rb, (N_RESAMPLES, rb))) - stat_a(rng.integers(0, ra, (N_RESAMPLES, ra)))
    draws = draws[np.isfinite(draws)]
    if draws.size == 0:
        return Delta(va, vb, delta, None)
    tail = 100 * (1 - CONFIDENCE) / 2
    low, high = np.percentile(draws, [tail, 100 - tail])
    return Delta(va, vb, delta, (min(float(low), delta), max(float(high), delta)))
