"""A numpy box blur with three sites: two perforable offset loops and a precision site.

    approxkit hotspots approxkit.examples.blur:workload
    approxkit profile approxkit.examples.blur:workload --max-error 0.02

The blur averages shifted copies of the image; perforating ``for dy``/``for dx`` averages
fewer of them (a sparser kernel), and ``bits`` rounds the input's mantissa first. Each offset
loop has only 2 * RADIUS + 1 = 7 iterations per entry, so a loop-scope rate like 0.125 skips
none of them: profile notes such a level instead of recommending it.
"""

from __future__ import annotations

import numpy as np

import approxkit as ak

RADIUS = 3


@ak.precision(args=("image",), levels=(4, 8, 12))
def prepared(image: np.ndarray) -> np.ndarray:
    """The image as float32 (its precision site scales the input's mantissa)."""
    return image.astype(np.float32)


@ak.approximable
def blur(image: np.ndarray) -> np.ndarray:
    """The mean of the image shifted by every offset in a (2 RADIUS + 1)^2 box."""
    src = prepared(image)
    acc = np.zeros_like(src)
    n = 0
    for dy in range(-RADIUS, RADIUS + 1):
        for dx in range(-RADIUS, RADIUS + 1):
            acc += np.roll(src, (dy, dx), axis=(0, 1))
            n += 1
    return acc / n


def make_cases(seed: int, count: int, size: int = 96) -> list[np.ndarray]:
    """``count`` seeded images: smooth gradients with noise, values in [0, 1]."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:size, 0:size] / size
    return [np.clip(np.sin(6 * x * rng.uniform(0.5, 2)) * y + rng.normal(0, 0.1, (size, size)), 0, 1)
            for _ in range(count)]


def quality(exact: np.ndarray, approx: np.ndarray, case: np.ndarray) -> float:
    """Mean absolute difference per pixel (values in [0, 1])."""
    return float(np.abs(exact - approx).mean())


workload = ak.Workload(
    name="blur", run=blur, quality=quality,
    cases=make_cases(seed=2, count=3), train=make_cases(seed=1, count=3),
)
