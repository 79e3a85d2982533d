"""Synthetic workloads for the explorer tests, with outcomes known in closed form.

`counting`: two loop sites ``a`` and ``b`` over ``n`` iterations; an iteration of ``b`` costs
twice the work of one of ``a``. Under rates (ra, rb) the error is (ra + rb) / 2 and, metered by
`CountingMeter` (joules = work units done), the energy saving is (ra + 2 rb) / 3 exactly.

`fragile`: one loop site; below a third of the steps the run raises, below half the endorse
check fails (exact re-run, counted as a fallback); `at_most_half` rejects rates above 0.5.
"""

from __future__ import annotations

import os
import time
from typing import Any

import approxkit as ak
from energy import Meter
from energy.meter import Sample

WORK = [0]
SITE_A = f"{__name__}.compute:a"
SITE_B = f"{__name__}.compute:b"
SITE_STEPS = f"{__name__}.fragile:steps"
SITE_SCALE = f"{__name__}.compute:scale"
LEVELS = ("modulo:0.2", "modulo:0.4", "modulo:0.6")


class CountingMeter(Meter):
    """A deterministic meter: the 'joules' of a window are the work units done in it."""

    name = "counting"

    def describe(self) -> str:
        return "test meter: work units of the synthetic workload"

    def _unavailable_reason(self) -> str | None:
        return None

    def _begin(self) -> Any:
        return WORK[0]

    def _end(self, sample: Sample, start: Any) -> None:
        sample.joules = float(WORK[0] - start)
        sample.source = "estimated: test counter of work units"
        sample.estimated = True


@ak.approximable
def compute(n: int) -> int:
    total = 0
    for _ in ak.loop(range(n), "a"):
        WORK[0] += 1
        total += 1
    for _ in ak.loop(range(n), "b"):
        WORK[0] += 2
        total += 1
    return total * ak.param("scale", 1)


def relative_shortfall(exact: int, approx: int, case: Any) -> float:
    return (exact - approx) / exact


counting = ak.Workload(
    "counting", run=compute, cases=[1000, 2000], quality=relative_shortfall, sites=[SITE_A, SITE_B]
)


@ak.approximable
def fragile(n: int) -> int:
    count = 0
    for _ in ak.loop(range(n), "steps"):
        WORK[0] += 1
        count += 1
    if count < n // 3:
        raise RuntimeError(f"only {count} of {n} steps ran")
    return ak.endorse(count, check=lambda c: c >= n // 2)


def at_most_half(config: ak.Config) -> ak.Verdict:
    rate = max((getattr(k, "rate", 0.0) for k in config.values()), default=0.0)
    return ak.Verdict(rate <= 0.5, f"rate {rate} {'<=' if rate <= 0.5 else '>'} 0.5 (pid {os.getpid()})")


fragile_workload = ak.Workload(
    "fragile", run=fragile, cases=[300, 600, 900], quality=relative_shortfall,
    constraints=(at_most_half,), sites=[SITE_STEPS],
)


def slow_run(n: int) -> int:
    """`compute` slowed down so that an interrupt lands in the middle of a study."""
    time.sleep(0.02)
    return compute(n)


slow = ak.Workload(
    "slow", run=slow_run, cases=[100, 200], quality=relative_shortfall, sites=[SITE_A, SITE_B]
)
