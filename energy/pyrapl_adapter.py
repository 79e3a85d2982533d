"""Measured energy through pyRAPL (optional: ``pip install 'approxkit[rapl]'``).

pyRAPL reads the same RAPL counters as `PowercapMeter` (package and dram per socket) but does
not correct counter wrap-around; a negative reading is reported as a `CounterError`, not used.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from energy.errors import CounterError
from energy.meter import Meter, Sample
from energy.powercap import RAPL_RESOLUTION_WINDOW_S


class PyRAPLMeter(Meter):
    """Measured energy from pyRAPL's package and dram counters, when pyRAPL is installed and works."""

    name = "pyrapl"
    resolution_window_s = RAPL_RESOLUTION_WINDOW_S

    def __init__(self) -> None:
        self._module: ModuleType | None = None
        self._problem: str | None = None
        self._probed = False

    def _probe(self) -> str | None:
        if not self._probed:
            self._probed = True
            try:
                import pyRAPL
            except ImportError:
                self._problem = "pyRAPL is not installed (pip install 'approxkit[rapl]')"
                return self._problem
            try:
                pyRAPL.setup()
                probe = pyRAPL.Measurement("approxkit-probe")
                probe.begin()
                probe.end()
            except Exception as exc:  # any failure inside pyRAPL means it cannot measure here
                self._problem = f"pyRAPL is installed but cannot read RAPL: {type(exc).__name__}: {exc}"
            else:
                self._module = pyRAPL
        return self._problem

    def describe(self) -> str:
        return "pyRAPL: RAPL package and dram counters per socket (no wrap-around correction)"

    def _repr_detail(self) -> str:
        return "measured RAPL through pyRAPL"

    def _unavailable_reason(self) -> str | None:
        return self._probe()

    def _begin(self) -> Any:
        assert self._module is not None
        measurement = self._module.Measurement("approxkit")
        measurement.begin()
        return measurement

    def _end(self, sample: Sample, start: Any) -> None:
        start.end()
        result = start.result
        domains: dict[str, float] = {}
        for i, uj in enumerate(result.pkg or ()):
            domains[f"package-{i}"] = uj / 1e6
        if result.dram:
            domains["dram"] = sum(result.dram) / 1e6
        negative = [k for k, v in domains.items() if v < 0]
        if negative:
            raise CounterError(
                f"pyRAPL reported negative energy for {', '.join(negative)}: its counter wrapped "
                "during the window and pyRAPL does not correct that; use the powercap meter"
            )
        if not domains:
            raise CounterError("pyRAPL recorded no package or dram energy for this window")
        sample.joules = sum(domains.values())
        sample.domains = domains
        sample.source = "measured: RAPL via pyRAPL " + "+".join(domains)
        sample.estimated = False
