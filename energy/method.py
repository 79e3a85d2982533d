"""The measuring method: calibrated windows, warm-up, repeats, medians and spread per call.

`measure(fn)` first finds how many calls make one window at least `min_window_s` long (and long
enough for the meter's counter resolution), runs `warmup` untimed windows, then `repeats`
measured windows, and reports per-call medians with (min, max) spreads. With `baseline=True`
each window is followed by an idle window of the same length whose energy, scaled to the
window's duration, is subtracted (so only the energy above idle is left; it may come out
negative when the work is lost in the noise, and is reported as such).
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from energy.errors import EnergyError
from energy.meter import Meter, Sample

#: Calibration multiplies the calls per window by at most this factor per step.
_MAX_GROWTH = 10
#: Calibration aims this much above the target so that jitter rarely leaves a window short.
_HEADROOM = 1.2


@dataclass(frozen=True)
class Measurement:
    """Per-call energy and time of a function, with the spread and provenance behind them."""

    joules: float | None  # median joules per call (None with the time-only meter)
    seconds: float  # median wall seconds per call
    cpu_seconds: float  # median process CPU seconds per call
    joules_spread: tuple[float, float] | None  # (min, max) per call over the windows
    seconds_spread: tuple[float, float]
    calls_per_window: int  # calibrated calls per window (a window cut short by jitter got more)
    repeats: int
    meter: str  # backend name: powercap / pyrapl / model / none
    source: str  # provenance label: "measured: ..." or "estimated: ..."
    estimated: bool
    domains: dict[str, float]  # median joules per call per domain
    baseline_subtracted: bool

    @property
    def watts(self) -> float | None:
        """Mean power over a call (median joules / median seconds), None without joules."""
        if self.joules is None or self.seconds <= 0:
            return None
        return self.joules / self.seconds

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict of every field."""
        return asdict(self)

    def __enter__(self) -> None:
        raise TypeError(MEASURE_IS_NOT_A_BLOCK)

    def __exit__(self, *exc: object) -> None:  # pragma: no cover - __enter__ always raises
        return None


#: What `with energy.measure(work):` (a common slip) is told to write instead.
MEASURE_IS_NOT_A_BLOCK = (
    "energy.measure(fn, ...) measures a function and returns a Measurement, it is not a "
    "context manager; to measure a block use `with energy.auto().measure() as sample:` "
    "(or `with meter.measure() as sample:`), to measure every call of a function decorate it "
    "with `@energy.measured`"
)


def _check(min_window_s: float, repeats: int, warmup: int) -> None:
    if not (isinstance(min_window_s, int | float) and math.isfinite(min_window_s)
            and min_window_s > 0):
        raise EnergyError(f"min_window_s must be a finite number of seconds > 0, got {min_window_s!r}")
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise EnergyError(f"repeats must be an integer >= 1, got {repeats!r}")
    if isinstance(warmup, bool) or not isinstance(warmup, int) or warmup < 0:
        raise EnergyError(f"warmup must be an integer >= 0, got {warmup!r}")


def calibrate(call: Callable[[], object], target_s: float) -> int:
    """The number of calls whose wall time is at least `target_s` (the calls also warm up)."""
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            call()
        elapsed = time.perf_counter() - t0
        if elapsed >= target_s:
            return n
        if elapsed <= 0:
            n *= _MAX_GROWTH
        else:
            n = max(n + 1, min(n * _MAX_GROWTH, math.ceil(n * target_s * _HEADROOM / elapsed)))


def window(meter: Meter, call: Callable[[], object], n: int, target_s: float) -> tuple[Sample, int]:
    """One measured window of at least `n` calls and `target_s` seconds: (sample, calls made).

    A window that comes out shorter than calibrated (jitter) is extended call by call, so
    every window is long enough for the counter.
    """
    with meter.measure() as sample:
        t0 = time.perf_counter()
        for _ in range(n):
            call()
        count = n
        while time.perf_counter() - t0 < target_s:
            call()
            count += 1
    return sample, count


def _idle(meter: Meter, seconds: float) -> Sample:
    with meter.measure() as sample:
        time.sleep(seconds)
    return sample


def subtract_idle(sample: Sample, idle: Sample) -> None:
    """Remove from `sample` the idle energy of an equally long window (scaled to its length)."""
    if sample.joules is None or idle.joules is None or idle.seconds <= 0:
        return
    scale = sample.seconds / idle.seconds
    sample.joules -= idle.joules * scale
    for key, joules in idle.domains.items():
        sample.domains[key] = sample.domains.get(key, 0.0) - joules * scale


def measure(
    fn: Callable[..., object] | None = None,
    *args: Any,
    meter: Meter | None = None,
    min_window_s: float = 0.1,
    repeats: int = 5,
    warmup: int = 1,
    baseline: bool = False,
    calls: int | None = None,
    **kwargs: Any,
) -> Measurement:
    """Energy and time per call of ``fn(*args, **kwargs)``, from `repeats` calibrated windows.

    `meter` defaults to `energy.auto()`. Each window repeats the call until it lasts at least
    `min_window_s` and the meter's `resolution_window_s`; `warmup` windows are run first and
    discarded; `baseline=True` subtracts the energy of an equally long idle window. `calls`
    skips the calibration with a count known from an earlier measurement (its
    ``calls_per_window``): a window still runs until it is long enough.
    """
    if fn is None:
        raise TypeError(MEASURE_IS_NOT_A_BLOCK)
    if not callable(fn):
        raise EnergyError(f"measure() needs a callable, got {fn!r}")
    _check(min_window_s, repeats, warmup)
    if meter is None:
        from energy.status import auto

        meter = auto()

    def call() -> object:
        return fn(*args, **kwargs)

    meter.check()  # fail now, with the reason, before calibrating
    target_s = max(min_window_s, meter.resolution_window_s)
    if calls is not None and (isinstance(calls, bool) or not isinstance(calls, int) or calls < 1):
        raise EnergyError(f"calls={calls!r} is not allowed; allowed: an integer >= 1 or None")
    n = calibrate(call, target_s) if calls is None else calls
    for _ in range(warmup):
        window(meter, call, n, target_s)
    windows = []
    for _ in range(repeats):
        sample, count = window(meter, call, n, target_s)
        if baseline:
            subtract_idle(sample, _idle(meter, sample.seconds))
        windows.append((sample, count))
    return _summarise(windows, n, meter, baseline)


def _summarise(
    windows: list[tuple[Sample, int]], n: int, meter: Meter, baseline: bool
) -> Measurement:
    seconds = [s.seconds / c for s, c in windows]
    first = windows[0][0]
    joules: list[float] | None = None
    if all(s.joules is not None for s, _ in windows):
        joules = [s.joules / c for s, c in windows if s.joules is not None]
    keys = dict.fromkeys(k for s, _ in windows for k in s.domains)
    domains = {k: statistics.median(s.domains.get(k, 0.0) / c for s, c in windows) for k in keys}
    return Measurement(
        joules=statistics.median(joules) if joules else None,
        seconds=statistics.median(seconds),
        cpu_seconds=statistics.median(s.cpu_seconds / c for s, c in windows),
        joules_spread=(min(joules), max(joules)) if joules else None,
        seconds_spread=(min(seconds), max(seconds)),
        calls_per_window=n,
        repeats=len(windows),
        meter=meter.name,
        source=first.source,
        estimated=first.estimated,
        domains=domains,
        baseline_subtracted=baseline and joules is not None,
    )
