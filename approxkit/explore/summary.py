"""From raw samples and outcomes to the numbers a report shows, with uncertainty intervals.

Speedup is ``sum(exact seconds) / sum(approx seconds)`` over the timed cases, each case's time
being the median of its repeats; energy saving is ``1 - sum(approx J) / sum(exact J)`` the same
way. Exact and approximate windows are interleaved, so repeat ``r`` is one paired sweep over the
cases; the 95 % interval is a percentile bootstrap over those sweeps (resampling whole sweeps
keeps each exact/approx pair together, so drift common to both cancels). With one repeat there
is nothing to resample and the interval is None.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from approxkit.explore.records import APPROX, EXACT, CaseOutcome, TimingSample

CONFIDENCE = 0.95
N_RESAMPLES = 999
Interval = tuple[float, float]


@dataclass(frozen=True)
class Metrics:
    """One version on one split of the cases (train or test)."""

    split: str
    n_cases: int
    n_timed: int
    repeats: int
    speedup: float | None
    speedup_interval: Interval | None
    mean_case_speedup: float | None
    seconds_exact: float | None
    seconds_approx: float | None
    energy_saving: float | None
    energy_saving_interval: Interval | None
    joules_exact: float | None
    joules_approx: float | None
    mean_error: float | None
    max_error: float | None
    pct_degraded: float
    pct_failed: float
    fallbacks: int
    failure_examples: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        for key in ("speedup_interval", "energy_saving_interval", "failure_examples"):
            data[key] = list(data[key]) if data[key] is not None else None
        return data


def summarize(
    split: str, outcomes: Sequence[CaseOutcome], samples: Sequence[TimingSample], seed: int = 0
) -> Metrics:
    """The metrics of one evaluation; deterministic for a given ``seed``."""
    n = len(outcomes)
    ok = [o for o in outcomes if not o.failed and o.error is not None]
    errors = [float(o.error) for o in ok if o.error is not None]
    seconds = paired(samples, "seconds")
    joules = paired(samples, "joules")
    speedup, speedup_iv = _ratio(seconds, seed, saving=False)
    saving, saving_iv = _ratio(joules, seed, saving=True)
    examples = tuple(dict.fromkeys(o.message for o in outcomes if o.failed and o.message))[:3]
    return Metrics(
        split=split,
        n_cases=n,
        n_timed=0 if seconds is None else seconds[0].shape[0],
        repeats=0 if seconds is None else seconds[0].shape[1],
        speedup=speedup,
        speedup_interval=speedup_iv,
        mean_case_speedup=_mean_case_ratio(seconds),
        seconds_exact=_total(seconds, 0),
        seconds_approx=_total(seconds, 1),
        energy_saving=saving,
        energy_saving_interval=saving_iv,
        joules_exact=_total(joules, 0),
        joules_approx=_total(joules, 1),
        mean_error=statistics.fmean(errors) if errors else None,
        max_error=max(errors) if errors else None,
        pct_degraded=100.0 * sum(o.degraded for o in ok) / n if n else 0.0,
        pct_failed=100.0 * sum(o.failed for o in outcomes) / n if n else 0.0,
        fallbacks=sum(o.fallbacks for o in outcomes),
        failure_examples=examples,
    )


def paired(samples: Sequence[TimingSample], field: str) -> tuple[np.ndarray, np.ndarray] | None:
    """Arrays exact[case, repeat] and approx[case, repeat] of ``field`` over the cases that
    have every repeat of both roles with a value; None when there are none."""
    table: dict[tuple[int, str], dict[int, float]] = {}
    for s in samples:
        value = getattr(s, field)
        if value is not None:
            table.setdefault((s.case, s.role), {})[s.repeat] = float(value)
    repeats = sorted({s.repeat for s in samples})
    cases = sorted({s.case for s in samples})
    rows = [
        c for c in cases
        if all(len(table.get((c, role), {})) == len(repeats) for role in (EXACT, APPROX))
    ]
    if not rows or not repeats:
        return None
    exact = np.array([[table[(c, EXACT)][r] for r in repeats] for c in rows])
    approx = np.array([[table[(c, APPROX)][r] for r in repeats] for c in rows])
    return exact, approx


def _total(pair: tuple[np.ndarray, np.ndarray] | None, which: int) -> float | None:
    return None if pair is None else float(np.median(pair[which], axis=1).sum())


def ratio_statistic(exact: np.ndarray, approx: np.ndarray, saving: bool) -> Callable[..., Any]:
    def stat(idx: np.ndarray, axis: int = -1) -> np.ndarray:
        idx = np.asarray(idx, dtype=int)
        e = np.median(exact[:, idx], axis=-1).sum(axis=0)
        a = np.median(approx[:, idx], axis=-1).sum(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return 1.0 - a / e if saving else e / a

    return stat


def _ratio(
    pair: tuple[np.ndarray, np.ndarray] | None, seed: int, *, saving: bool
) -> tuple[float | None, Interval | None]:
    if pair is None:
        return None, None
    exact, approx = pair
    stat = ratio_statistic(exact, approx, saving)
    point = float(stat(np.arange(exact.shape[1])))
    if not np.isfinite(point):
        return None, None
    if exact.shape[1] < 2:
        return point, None
    from scipy import stats as scipy_stats  # ~0.5 s to import: only when a study is summarised

    result = scipy_stats.bootstrap(
        (np.arange(exact.shape[1]),), stat, vectorized=True, n_resamples=N_RESAMPLES,
        confidence_level=CONFIDENCE, method="percentile", random_state=np.random.default_rng(seed),
    )
    low, high = float(result.confidence_interval.low), float(result.confidence_interval.high)
    if not (np.isfinite(low) and np.isfinite(high)):
        return point, None
    return point, (min(low, point), max(high, point))


def _mean_case_ratio(pair: tuple[np.ndarray, np.ndarray] | None) -> float | None:
    if pair is None:
        return None
    e = np.median(pair[0], axis=1)
    a = np.median(pair[1], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = e / a
    ratios = ratios[np.isfinite(ratios)]
    return float(ratios.mean()) if ratios.size else None
