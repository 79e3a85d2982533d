"""Estimated energy: this process's CPU time times a stated power per busy hardware thread.

The model is ``joules = cpu_seconds x watts_per_thread``. Its power figure comes, in this
order, from the caller (``ModelMeter(watts_per_thread=...)``, the CLI's ``--cpu-watts``), from a
small TDP table of known CPU models (TDP / hardware threads), or from a 4 W default. Every sample
says which; `Sample.estimated` is always True. CPU time is the kernel's per-process CPU clock
(`time.process_time`: all threads, nanosecond resolution; psutil reports the same quantity in
10 ms ticks and at 50x the cost of a read).
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from pathlib import Path

import psutil

from energy.errors import EnergyError
from energy.meter import Meter, Sample

DEFAULT_WATTS_PER_THREAD = 4.0

#: Known CPUs: (pattern matched against the model name, TDP in W, hardware threads), from the
#: vendors' spec sheets. A CPU not listed uses the default.
TDP_TABLE: tuple[tuple[str, float, int], ...] = (
    (r"i5-8250U\b", 15.0, 8),
    (r"i7-8650U\b", 15.0, 8),
    (r"i7-7700K\b", 91.0, 8),
    (r"i7-8700K\b", 95.0, 12),
    (r"i7-9700K\b", 95.0, 8),
    (r"i9-9900K\b", 95.0, 16),
    (r"Xeon\(R\) CPU E5-2680 v4\b", 120.0, 28),
    (r"Xeon\(R\) CPU E5-2690 v4\b", 135.0, 28),
    (r"Xeon\(R\) Gold 6248\b", 150.0, 40),
    (r"Xeon\(R\) Platinum 8180\b", 205.0, 56),
    (r"Ryzen 7 5800X\b", 105.0, 16),
    (r"Ryzen 9 5950X\b", 105.0, 32),
    (r"EPYC 7742\b", 225.0, 128),
    (r"EPYC 7763\b", 280.0, 128),
)


@lru_cache(maxsize=1)
def cpu_model_name() -> str:
    """The CPU's model name from /proc/cpuinfo ('' where it does not say)."""
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return ""
    match = re.search(r"^model name\s*:\s*(.+)$", text, re.MULTILINE)
    return match.group(1).strip() if match else ""


def _watts(w: float) -> str:
    """3 significant digits, always with a decimal point: 4.0, 1.88, 15.0."""
    return str(float(f"{w:.3g}"))


def tdp_for(model_name: str) -> tuple[float, int] | None:
    """(TDP watts, hardware threads) for a CPU model the table knows, else None."""
    for pattern, tdp, threads in TDP_TABLE:
        if re.search(pattern, model_name):
            return tdp, threads
    return None


class ModelMeter(Meter):
    """Estimated energy from CPU time; the power model and its source are in every sample."""

    name = "model"
    resolution_window_s = 0.0

    def __init__(self, watts_per_thread: float | None = None, *, cpu_model: str | None = None):
        model_name = cpu_model_name() if cpu_model is None else cpu_model
        if watts_per_thread is not None:
            w = watts_per_thread
            if isinstance(w, bool) or not isinstance(w, int | float) or not math.isfinite(w) or w <= 0:
                raise EnergyError(
                    f"watts per hardware thread must be a finite number > 0, got {w!r}"
                )
            self.watts_per_thread = float(w)
            basis = "user-given"
        elif (known := tdp_for(model_name)) is not None:
            tdp, threads = known
            self.watts_per_thread = tdp / threads
            basis = f"TDP {tdp:g} W / {threads} threads of {model_name}"
        else:
            self.watts_per_thread = DEFAULT_WATTS_PER_THREAD
            basis = "default"
        self.basis = basis
        self.source = f"estimated: model, {_watts(self.watts_per_thread)} W per hardware thread ({basis})"

    def describe(self) -> str:
        threads = psutil.cpu_count(logical=True) or 1
        return (
            f"estimated: this process's CPU time x {_watts(self.watts_per_thread)} W per busy "
            f"hardware thread ({self.basis}); {threads} hardware threads here, so at most "
            f"{_watts(threads * self.watts_per_thread)} W"
        )

    def _repr_detail(self) -> str:
        return f"{_watts(self.watts_per_thread)} W per hardware thread, estimated"

    def _unavailable_reason(self) -> str | None:
        return None

    def _begin(self) -> None:
        return None  # the window's CPU time is all the model needs

    def _end(self, sample: Sample, start: None) -> None:
        joules = sample.cpu_seconds * self.watts_per_thread
        sample.joules = joules
        sample.domains = {"cpu": joules}
        sample.source = self.source
        sample.estimated = True
