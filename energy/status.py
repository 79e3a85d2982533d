"""Which meters work here and why: `meters()`, `auto()`, `get_meter()`, and their report."""

from __future__ import annotations

from typing import Any

from energy.errors import EnergyError
from energy.meter import Meter, MeterStatus
from energy.model import ModelMeter
from energy.null import NullMeter
from energy.powercap import PowercapMeter
from energy.pyrapl_adapter import PyRAPLMeter

NAMES = ("powercap", "pyrapl", "model", "none")


def candidates(*, watts_per_thread: float | None = None) -> list[Meter]:
    """One meter per backend, in preference order; `watts_per_thread` configures the model."""
    return [PowercapMeter(), PyRAPLMeter(), ModelMeter(watts_per_thread), NullMeter()]


def meters(*, watts_per_thread: float | None = None) -> list[MeterStatus]:
    """The status of every backend, in preference order: powercap, pyrapl, model, none."""
    return [meter.status() for meter in candidates(watts_per_thread=watts_per_thread)]


def auto(*, watts_per_thread: float | None = None) -> Meter:
    """The first available meter in preference order (the model always is, so `NullMeter`
    is only used when asked for by name)."""
    for meter in candidates(watts_per_thread=watts_per_thread):
        if meter.status().available:
            return meter
    raise AssertionError("the time-only meter is always available")  # pragma: no cover


def get_meter(name: str, *, watts_per_thread: float | None = None) -> Meter:
    """The meter called `name` (``auto`` or one of `NAMES`), checked to work here."""
    if name == "auto":
        return auto(watts_per_thread=watts_per_thread)
    if name not in NAMES:
        raise EnergyError(f"unknown meter {name!r}; choose from auto, {', '.join(NAMES)}")
    meter = candidates(watts_per_thread=watts_per_thread)[NAMES.index(name)]
    meter.check()
    return meter


def report(statuses: list[MeterStatus], chosen: str) -> dict[str, Any]:
    """The JSON form of the meter table: every backend with its reason, and auto()'s choice."""
    return {
        "meters": [
            {"name": s.name, "available": s.available, "reason": s.reason} for s in statuses
        ],
        "auto": chosen,
    }


def table(statuses: list[MeterStatus], chosen: str) -> Any:
    """A rich Table of the backends: available or not, why, and which one auto() picks."""
    from rich.markup import escape
    from rich.table import Table

    out = Table(title="energy meters (preference order)")
    out.add_column("meter")
    out.add_column("available")
    out.add_column("auto()")
    out.add_column("why", overflow="fold")
    for s in statuses:
        out.add_row(
            s.name,
            "[green]yes[/]" if s.available else "[red]no[/]",
            "[bold]<- picked[/]" if s.name == chosen else "",
            escape(s.reason),
        )
    return out

