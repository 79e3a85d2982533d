"""Timing versions: time and energy of the exact and the approximate run of each case.

Timing always runs alone in the calling process, after a version's parallel judging is
finished, so no measured window overlaps other work of the study.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import energy
from approxkit.config import Config
from approxkit.explore.judging import cases_of
from approxkit.explore.records import APPROX, EXACT, MeterInfo, TimingSample
from approxkit.runtime import exact, use
from approxkit.workload import Workload


@dataclass(frozen=True)
class Timer:
    """How a study times its versions: the meter, sweeps over the cases, the shortest window."""

    meter: energy.Meter
    repeats: int = 5
    min_window_s: float = 0.1
    warmup: bool = True

    def time(
        self, workload: Workload, config: Config, split: str, indices: Sequence[int]
    ) -> tuple[list[TimingSample], MeterInfo]:
        """Time and meter the exact and the approximate run of each case, interleaved.

        Each repeat is one sweep over the cases; within a case the two runs alternate which goes
        first, so slow drift (thermal, frequency) hits both alike. A case whose run raises here
        is left untimed (its quality outcome already records the failure).
        """
        cases = cases_of(workload, split)

        def exact_call(case: Any) -> Any:
            with exact():
                return workload.run(case)

        def approx_call(case: Any) -> Any:
            with use(config):
                return workload.run(case)

        timed = list(indices)
        if self.warmup:
            timed = [i for i in timed if _runs(exact_call, cases[i]) and _runs(approx_call, cases[i])]
        samples: list[TimingSample] = []
        info = MeterInfo(self.meter.name)
        broken: set[int] = set()
        calls: dict[tuple[int, str], int] = {}  # calibrated once per case and role, then reused
        for r in range(self.repeats):
            for i in timed:
                if i in broken:
                    continue
                order = [(EXACT, exact_call), (APPROX, approx_call)]
                if (r + i) % 2:
                    order.reverse()
                for role, fn in order:
                    try:
                        m = energy.measure(
                            fn, cases[i], meter=self.meter, min_window_s=self.min_window_s,
                            repeats=1, warmup=0, calls=calls.get((i, role)),
                        )
                        calls[i, role] = m.calls_per_window
                    except Exception:  # noqa: BLE001 - nondeterministic failure: leave the case untimed
                        broken.add(i)
                        break
                    if not info.source:
                        info = MeterInfo(m.meter, m.source, m.estimated)
                    samples.append(TimingSample(
                        i, r, role, m.seconds, m.cpu_seconds, m.joules, m.calls_per_window,
                    ))
        return [s for s in samples if s.case not in broken], info


def _runs(fn: Callable[[Any], Any], case: Any) -> bool:
    try:
        fn(case)
    except Exception:  # noqa: BLE001 - such a case is left untimed
        return False
    return True
