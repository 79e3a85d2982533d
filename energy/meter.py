"""The meter interface shared by every backend: `Meter`, its `Sample` and its `MeterStatus`.

A backend implements three things: why it cannot measure here (`_unavailable_reason`), a cheap
counter snapshot at the start of a window (`_begin`) and, at its end, the arithmetic that turns
the start and a second snapshot into joules (`_end`). `Meter.measure()` brackets a block with
wall-clock and process-CPU time between those two calls.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from types import TracebackType
from typing import Any, ClassVar

from energy.errors import MeterUnavailableError


@dataclass(frozen=True)
class MeterStatus:
    """Whether one backend can measure on this machine, and why (or why not)."""

    name: str
    available: bool
    reason: str


@dataclass(slots=True)
class Sample:
    """One measured window, filled when the ``with meter.measure()`` block exits.

    `joules` is the energy of the window (None only for the time-only ``none`` meter),
    `domains` the energy per RAPL domain (or ``cpu`` for the model), `source` the provenance
    label (``measured: ...`` or ``estimated: ...``) and `estimated` whether a model made it.
    """

    joules: float | None = None
    domains: dict[str, float] = field(default_factory=dict)
    seconds: float = 0.0
    cpu_seconds: float = 0.0
    source: str = ""
    estimated: bool = False
    meter: str = ""
    started_at: float = 0.0  # when the window opened (Unix time, seconds): the log's timestamp


class Meter(ABC):
    """An energy meter: ``with meter.measure() as s: ...`` fills the `Sample` ``s`` on exit."""

    name: ClassVar[str]
    #: Shortest window the counter resolves to about 1 % (used by `energy.measure`).
    resolution_window_s: ClassVar[float] = 0.0

    _ready: bool = False  # set once a `measure()` found the meter usable

    def status(self) -> MeterStatus:
        """Whether this meter works here; the reason names what was found or what is missing."""
        reason = self._unavailable_reason()
        if reason is None:
            return MeterStatus(self.name, True, self.describe())
        return MeterStatus(self.name, False, reason)

    def check(self) -> None:
        """Raise `MeterUnavailableError`, with the reason, if this meter cannot measure here."""
        if not self._ready:
            reason = self._unavailable_reason()
            if reason is not None:
                raise MeterUnavailableError(f"meter {self.name!r} cannot measure here: {reason}")
            self._ready = True

    def measure(self) -> Window:
        """A context manager measuring the enclosed block; raises `MeterUnavailableError`."""
        self.check()
        return Window(self)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._repr_detail()})"

    def _repr_detail(self) -> str:
        """What this meter is, for `repr` (cheap: no counters are read)."""
        return self.name

    @abstractmethod
    def describe(self) -> str:
        """What this meter measures here (shown when it is available)."""

    @abstractmethod
    def _unavailable_reason(self) -> str | None:
        """None when the meter works, else a sentence saying why not and what would help."""

    @abstractmethod
    def _begin(self) -> Any:
        """Snapshot the counters at the start of a window, as cheaply as possible."""

    @abstractmethod
    def _end(self, sample: Sample, start: Any) -> None:
        """Snapshot again and set joules, domains, source and estimated of `sample`.

        `sample.seconds` and `sample.cpu_seconds` are already set when this is called.
        """


class Window:
    """The context manager `Meter.measure` returns; one per measured block."""

    __slots__ = ("_meter", "_sample", "_start", "_t0", "_c0")

    def __init__(self, meter: Meter) -> None:
        self._meter = meter
        self._sample = Sample(meter=meter.name)

    def __enter__(self) -> Sample:
        self._sample.started_at = time.time()
        self._start = self._meter._begin()
        self._c0 = time.process_time()
        self._t0 = time.perf_counter()
        return self._sample

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        t1 = time.perf_counter()
        c1 = time.process_time()
        sample = self._sample
        sample.seconds = t1 - self._t0
        sample.cpu_seconds = c1 - self._c0
        if exc_type is None:
            self._meter._end(sample, self._start)
