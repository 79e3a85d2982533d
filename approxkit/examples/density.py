"""A kernel density estimate with three sites of three kinds: a perforable sample loop, an
approximately memoized kernel and a resolution param.

    approxkit hotspots approxkit.examples.density:workload
    approxkit profile approxkit.examples.density:workload --max-error 0.02

The estimate adds one Gaussian bump per sample, evaluated on a grid of points. Perforating
``for x`` adds the bumps of a subsample (rescaled: it is a mean); the memo reuses the bump of a
sample within its tolerance; ``resolution`` evaluates the bumps on a coarser grid and
interpolates the estimate back to the full one.
"""

from __future__ import annotations

import functools
import math

import numpy as np

import approxkit as ak

POINTS = 2048
BANDWIDTH = 0.04


@functools.cache
def _grid(points: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, points)


@ak.memoize(levels=(0.002, 0.005, 0.01))
def bump(x: float, points: int) -> np.ndarray:
    """The kernel of one sample at ``x`` on a grid of ``points`` points in [0, 1]."""
    return np.exp(-0.5 * ((_grid(points) - x) / BANDWIDTH) ** 2)


@ak.approximable
def density(samples: list[float]) -> np.ndarray:
    """The density of ``samples`` at `POINTS` points in [0, 1]."""
    points = int(ak.param("resolution", POINTS, levels=(1024, 512, 256)))
    total = np.zeros(points)
    n = 0
    for x in samples:
        total += bump(x, points)
        n += 1
    estimate = total / (n * BANDWIDTH * math.sqrt(2 * math.pi))
    return estimate if points == POINTS else np.interp(_grid(POINTS), _grid(points), estimate)


def make_cases(seed: int, count: int, samples: int = 1000) -> list[list[float]]:
    """``count`` seeded sample sets from a mixture of three Gaussians, kept inside [0, 1]."""
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(count):
        centres = rng.uniform(0.2, 0.8, 3)
        drawn = centres[rng.integers(0, 3, samples)] + rng.normal(0, 0.07, samples)
        cases.append(np.clip(drawn, 0, 1).tolist())
    return cases


def quality(exact: np.ndarray, approx: np.ndarray, case: list[float]) -> float:
    """Mean absolute difference, relative to the exact density's peak."""
    return float(np.abs(exact - approx).mean() / exact.max())


workload = ak.Workload(
    name="density", run=density, quality=quality,
    cases=make_cases(seed=2, count=3), train=make_cases(seed=1, count=3),
)
