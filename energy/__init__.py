"""energy: measured, honestly labelled energy for a block of code or a function call.

    import energy
    energy.meters()                      # every backend, available or not, and why
    meter = energy.auto()                # powercap > pyrapl > model (> none by name)
    with meter.measure() as s:
        work()
    s.joules, s.domains, s.seconds, s.cpu_seconds, s.source, s.estimated
    m = energy.measure(work, repeats=5)  # per-call medians and spread: a `Measurement`

    @energy.measured                     # every call measured, kept in plan.samples
    def plan(...): ...
    plan.samples.to_csv("energy.csv")    # a CodeCarbon-style log, appended

Every number says where it came from: ``measured: RAPL powercap package-0+dram`` or
``estimated: model, 4.0 W per hardware thread (default)``. See docs/energy.md.
"""

from energy.decorator import Measured, Samples, measured
from energy.errors import CounterError, CounterWrapError, EnergyError, MeterUnavailableError
from energy.log import write_csv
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
    "Measured",
    "Measurement",
    "Meter",
    "MeterStatus",
    "MeterUnavailableError",
    "ModelMeter",
    "NullMeter",
    "PowercapMeter",
    "PyRAPLMeter",
    "Sample",
    "Samples",
    "auto",
    "get_meter",
    "measure",
    "measured",
    "meters",
    "write_csv",
]
