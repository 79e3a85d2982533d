"""Per-stage accounting of a pipeline run: wall time and energy of each named stage.

Energy comes from an `energy` meter (RAPL where the machine has it, else the CPU-time model),
and every stage says which: ``source`` is the meter's label, e.g. ``estimated: model, 4 W per
hardware thread (default)``. The pipeline code names its stages; it knows nothing of meters.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache

import energy


@dataclass(frozen=True, slots=True)
class Stage:
    """One stage of a run: its name, wall-clock seconds, joules (None when the meter measures
    time only), CPU seconds and the energy's source label."""

    name: str
    seconds: float
    joules: float | None
    cpu_seconds: float
    source: str

    @property
    def estimated(self) -> bool:
        """Whether the energy is a model's estimate rather than a hardware counter's."""
        return self.source.startswith("estimated")


@cache
def default_meter() -> energy.Meter:
    """The best meter here (`energy.auto`), chosen once per process."""
    return energy.auto()


class StageMeter:
    """Measures stages: ``with meter.stage("repair"): ...`` appends a `Stage`; a stage entered
    again (a method that alternates searches and solves) adds its time and energy to the one
    of that name."""

    def __init__(self, meter: energy.Meter | None = None) -> None:
        self.meter = default_meter() if meter is None else meter
        self.stages: list[Stage] = []

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        with self.meter.measure() as sample:
            yield
        stage = Stage(name, sample.seconds, sample.joules, sample.cpu_seconds, sample.source)
        for k, seen in enumerate(self.stages):
            if seen.name == name:
                joules = (None if seen.joules is None or stage.joules is None
                          else seen.joules + stage.joules)
                self.stages[k] = Stage(name, seen.seconds + stage.seconds, joules,
                                       seen.cpu_seconds + stage.cpu_seconds, seen.source)
                return
        self.stages.append(stage)
