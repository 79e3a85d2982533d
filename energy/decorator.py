"""``@energy.measured``: the energy of every call of a function, in the style of pyJoules'
``@measure_energy``.

    @energy.measured                      # or @energy.measured(meter=energy.ModelMeter(10))
    def plan(grid): ...

    plan(g); plan(g)
    plan.samples                          # one energy.Sample per call, oldest first
    plan.samples.to_csv("energy.csv")     # appended, CodeCarbon-style (see energy.log)

Each call is one window of the meter (`Meter.measure`), so a call shorter than the meter's
resolution (about 100 ms for RAPL) is read coarsely: for short calls use `energy.measure`,
which repeats the call until a window is long enough.
"""

from __future__ import annotations

import functools
import os
import types
from collections.abc import Callable
from typing import Any, Generic, ParamSpec, TypeVar, overload

from energy.errors import EnergyError
from energy.log import write_csv
from energy.meter import Meter, Sample

P = ParamSpec("P")
R = TypeVar("R")


class Samples(list[Sample]):
    """The samples of a measured function, one per call, named after the function."""

    def __init__(self, name: str) -> None:
        super().__init__()
        self.name = name

    def to_csv(self, path: str | os.PathLike[str]) -> int:
        """Append one row per sample to ``path`` (``-``: standard output); returns the rows."""
        return write_csv(self, path, self.name)


class Measured(Generic[P, R]):
    """A function whose every call is measured; calls it and keeps a `Sample` per call."""

    def __init__(self, fn: Callable[P, R], meter: Meter | None) -> None:
        functools.update_wrapper(self, fn)
        self.__wrapped__ = fn
        self.meter = meter
        self.samples = Samples(getattr(fn, "__qualname__", repr(fn)))

    def __call__(self, *args: P.args, **kwargs: P.kwargs) -> R:
        if self.meter is None:
            from energy.status import auto

            self.meter = auto()
        with self.meter.measure() as sample:
            result = self.__wrapped__(*args, **kwargs)
        self.samples.append(sample)
        return result

    def __get__(self, instance: object, owner: type | None = None) -> Any:
        """As a method: bound to the instance, sharing this function's samples."""
        return self if instance is None else types.MethodType(self, instance)

    def __repr__(self) -> str:
        return (f"<measured {self.samples.name} ({len(self.samples)} "
                f"call{'' if len(self.samples) == 1 else 's'}) by {self.meter!r}>")


@overload
def measured(fn: Callable[P, R], /) -> Measured[P, R]: ...


@overload
def measured(*, meter: Meter | None = None) -> Callable[[Callable[P, R]], Measured[P, R]]: ...


def measured(fn: Callable[P, R] | None = None, /, *,
             meter: Meter | None = None) -> Any:
    """Measure every call of the decorated function with ``meter`` (default `energy.auto()`,
    chosen at the first call) and keep the samples in ``fn.samples``.

    A call that raises is not recorded (its window has no energy reading)."""
    if meter is not None and not isinstance(meter, Meter):
        raise EnergyError(f"meter={meter!r} is not an energy meter; allowed: an energy.Meter "
                          "such as energy.auto() or energy.ModelMeter(), or None")
    if fn is None:
        return lambda f: Measured(f, meter)
    if isinstance(fn, Meter):
        raise EnergyError(f"@energy.measured({fn!r}): pass the meter by name, "
                          "@energy.measured(meter=...)")
    if not callable(fn):
        raise EnergyError(f"@energy.measured decorates a function, got {fn!r}")
    return Measured(fn, meter)
