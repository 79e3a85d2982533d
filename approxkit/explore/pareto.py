"""The Pareto front of (cost, error) points, both minimised."""

from __future__ import annotations

from collections.abc import Sequence


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point dominates, in input order.

    ``q`` dominates ``p`` when ``q`` is no worse in both coordinates and better in one; equal
    points do not dominate each other, so duplicates on the front all stay. O(n log n).
    """
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front: list[int] = []
    best_error = float("inf")  # smallest error among points with strictly smaller cost
    i = 0
    while i < len(order):
        cost = points[order[i]][0]
        j = i
        while j < len(order) and points[order[j]][0] == cost:
            j += 1
        group = order[i:j]  # same cost, sorted by error
        lowest = points[group[0]][1]
        if lowest < best_error:
            front.extend(k for k in group if points[k][1] == lowest)
        best_error = min(best_error, lowest)
        i = j
    return sorted(front)
