"""Monte Carlo integration whose sampling loop may be perforated: the smallest useful workload.

    approxkit profile approxkit.examples.montecarlo:workload --levels modulo:0.5,modulo:0.75

Each case estimates the integral of a smooth function over [0, 1] from a few thousand seeded
samples. Perforating the sampling loop averages fewer samples: faster, and the estimate drifts
from the exact one by the relative error the workload's quality reports (degraded above 1 %).
"""

from __future__ import annotations

import math

import numpy as np

import approxkit as ak

SAMPLES_SITE = f"{__name__}.integrate:samples"
Case = tuple[float, list[float]]  # (frequency, sample points in [0, 1])


@ak.approximable
def integrate(frequency: float, xs: list[float]) -> float:
    """The mean of ``1 + sin(frequency * x)**2`` over the sample points ``xs``."""
    total = 0.0
    count = 0
    for x in ak.loop(xs, "samples"):
        total += 1.0 + math.sin(frequency * x) ** 2
        count += 1
    return total / count


def make_cases(seed: int, count: int, samples: int = 4000) -> list[Case]:
    """``count`` seeded cases: a frequency in [1, 20] and ``samples`` uniform points."""
    rng = np.random.default_rng(seed)
    return [(float(rng.uniform(1, 20)), rng.random(samples).tolist()) for _ in range(count)]


def run(case: Case) -> float:
    return integrate(*case)


def quality(exact: float, approx: float, case: Case) -> ak.Quality:
    """Relative error of the estimate; degraded when above 1 %."""
    error = abs(approx - exact) / abs(exact)
    return ak.Quality(error, degraded=error > 0.01)


workload = ak.Workload(
    name="montecarlo",
    run=run,
    cases=make_cases(seed=2, count=6),
    train=make_cases(seed=1, count=6),
    quality=quality,
    sites=[SAMPLES_SITE],
)
