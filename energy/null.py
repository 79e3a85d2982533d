"""The time-only meter: wall and CPU seconds, no joules. Always available, chosen last."""

from __future__ import annotations

from energy.meter import Meter, Sample

SOURCE = "none: time only, no energy meter"


class NullMeter(Meter):
    """Measures seconds and CPU seconds; `Sample.joules` stays None and says so in `source`."""

    name = "none"

    def describe(self) -> str:
        return "time only: wall and CPU seconds, no joules"

    def _repr_detail(self) -> str:
        return "time only, no joules"

    def _unavailable_reason(self) -> str | None:
        return None

    def _begin(self) -> None:
        return None

    def _end(self, sample: Sample, start: None) -> None:
        sample.source = SOURCE
