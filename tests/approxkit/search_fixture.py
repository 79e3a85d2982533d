"""Workloads for the search and hotspots tests (see `workloads_fixture` for the counting meter).

`short`: a loop of 4 iterations per entry (modulo:0.2 skips none of them, modulo:0.5 two) and
a helper that never runs. `native`: a compiled-style site through ``ak.declare``/``active``/
``record`` that sleeps, beside a Python loop that sleeps less. `memo_heavy`: a memoised
function so cheap that quantising its argument costs far more than calling it.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

import approxkit as ak
from tests.approxkit import workloads_fixture as fx

SHORT = f"{__name__}.short_run:for__k"
OUTER = f"{__name__}.short_run:for__i"
NEVER = f"{__name__}.never_called:for_x"
NATIVE = f"{__name__}.kernel:steps"
SLEEPY = f"{__name__}.native_run:for__t"
MEMO = f"{__name__}.first:memo"


@ak.approximable
def short_run(n: int) -> int:
    total = 0
    for _i in range(n):
        for _k in range(4):
            fx.WORK[0] += 1
            total += 1
    return total


@ak.approximable
def never_called(xs: list[int]) -> int:
    s = 0
    for x in xs:
        s += x
    return s


short = ak.Workload("short", run=short_run, cases=[50, 80], quality=fx.relative_shortfall,
                    sites=[SHORT, NEVER])

ak.declare(NATIVE, "loop", ["modulo:0.5"])


def kernel(steps: int) -> int:
    """A stand-in for compiled code: reads its knob, works, reports its counts."""
    knob = ak.active(NATIVE)
    run = steps if knob.is_exact else steps // 2
    time.sleep(0.004)
    ak.record(NATIVE, executed=run, skipped=steps - run, entries=3)
    return run


@ak.approximable
def native_run(steps: int) -> int:
    for _t in range(2):
        time.sleep(0.0005)
    return kernel(steps)


native = ak.Workload("native", run=native_run, cases=[10, 20], quality=fx.relative_shortfall,
                     sites=[NATIVE, SLEEPY])


@ak.memoize(levels=[0.5])
def first(values: np.ndarray) -> float:
    return float(values[0])


def memo_run(case: int) -> float:
    values = np.linspace(0.0, 1.0, 20_000) + case
    return sum(first(values) for _ in range(20))


def absolute(exact: float, approx: float, case: Any) -> float:
    return abs(exact - approx)


memo_heavy = ak.Workload("memo_heavy", run=memo_run, cases=[0, 1], quality=absolute, sites=[MEMO],
                         max_error=0.1)


SLOW_MEMO = f"{__name__}.slow_lookup:memo"
SLOW_BITS = f"{__name__}.slow_scaled:precision"
SLOW_PARAM = f"{__name__}.slow_calls_run:passes"


@ak.memoize(levels=[0.5])
def slow_lookup(x: float) -> float:
    time.sleep(0.002)
    return x


@ak.precision(levels=[8])
def slow_scaled(x: float) -> float:
    time.sleep(0.001)
    return x


@ak.approximable
def slow_calls_run(case: int) -> float:
    """3 memo calls of 2 ms and 2 precision calls of 1 ms inside 1 ms of its own work."""
    passes = int(ak.param("passes", 3, levels=(2, 1)))
    time.sleep(0.001)
    return sum(slow_lookup(float(case + i)) for i in range(passes)) + slow_scaled(1.0) + slow_scaled(2.0)


slow_calls = ak.Workload("slow_calls", run=slow_calls_run, cases=[0, 1], quality=absolute,
                         sites=[SLOW_MEMO, SLOW_BITS, SLOW_PARAM])
