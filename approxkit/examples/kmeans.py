"""One k-means step per iteration, as a new user would write it, with a perforable point loop.

    approxkit hotspots approxkit.examples.kmeans:workload
    approxkit profile approxkit.examples.kmeans:workload --max-error 0.05

Perforating ``for i`` updates the centroids from a sample of the points (the idea of
mini-batch k-means): faster, and the centroids move a little from the exact ones. The loop
that re-seeds empty clusters is a site too, but on these cases it never runs: hotspots says
so and profile leaves it out.
"""

from __future__ import annotations

import numpy as np

import approxkit as ak

ITERATIONS = 4
Case = tuple[np.ndarray, np.ndarray]  # (points n x 2, initial centroids k x 2)


@ak.approximable
def kmeans_step(points: np.ndarray, centroids: np.ndarray) -> np.ndarray:
    """Assign every point to its nearest centroid and move each centroid to its points' mean."""
    k = len(centroids)
    sums = np.zeros_like(centroids)
    counts = np.zeros(k)
    for i in range(len(points)):
        j = int(((centroids - points[i]) ** 2).sum(axis=1).argmin())
        sums[j] += points[i]
        counts[j] += 1
    moved = centroids.copy()
    for j in range(k):
        if counts[j]:
            moved[j] = sums[j] / counts[j]
    for e in np.flatnonzero(counts == 0):  # empty clusters: re-seed at the farthest point
        moved[e] = points[int(((points - moved[0]) ** 2).sum(axis=1).argmax())]
    return moved


def make_cases(seed: int, count: int, n: int = 300, k: int = 4) -> list[Case]:
    """``count`` seeded blob data sets of ``n`` points around ``k`` centres."""
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(count):
        centres = rng.uniform(-10, 10, (k, 2))
        points = centres[rng.integers(0, k, n)] + rng.normal(0, 1.0, (n, 2))
        cases.append((points, points[rng.choice(n, k, replace=False)].copy()))
    return cases


def run(case: Case) -> np.ndarray:
    points, centroids = case
    for _ in range(ITERATIONS):
        centroids = kmeans_step(points, centroids)
    return centroids


def quality(exact: np.ndarray, approx: np.ndarray, case: Case) -> ak.Quality:
    """How far the centroids moved from the exact ones, relative to the data's spread."""
    spread = float(np.ptp(case[0], axis=0).max())
    error = float(np.sqrt(((exact - approx) ** 2).sum(axis=1)).max()) / spread
    return ak.Quality(error, degraded=error > 0.01)


workload = ak.Workload(
    name="kmeans", run=run, quality=quality,
    cases=make_cases(seed=2, count=4), train=make_cases(seed=1, count=4),
)
