"""energy: measured, honestly labelled energy for a block of code or a function call.

    import energy
    energy.meters()                      # every backend, available or not, and why
    meter = energy.auto()                # powercap > pyrapl > model (> none by name)
    with meter.measure() as s:
        work()
    s.joules, s.domains, s.seconds, s.cpu_seconds, s.source, s.estimated
    m = energy.measure(work, repeats=5)  # per-call medians and spread: a `Measurement`

Every number says where it came from: ``measured: RAPL powercap package-0+dram`` or
``estimated: model, 4.0 W per hardware thread (default)``. See docs/energy.md.
"""

from energy.errors import CounterError, CounterWrapError, EnergyError, MeterUnavailableError
from energy.meter import Meter, MeterStatus, Sample
from energy.method import Measurement, measure
from energy.model import ModelMeter
from energy.null import NullMeter
from energy.powercap import PowercapMeter
from energy.pyrapl_adapter import PyRAPLMeter
from energy.status import auto, get_meter, meters

__all__ = [
    "CounterError",
    "CounterWrapError",
    "EnergyError",
    "Measurement",
    "Meter",
    "MeterStatus",
    "MeterUnavailableError",
    "ModelMeter",
    "NullMeter",
    "PowercapMeter",
    "PyRAPLMeter",
    "Sample",
    "auto",
    "get_meter",
    "measure",
    "meters",
]
