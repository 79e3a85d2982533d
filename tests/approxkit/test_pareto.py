"""The Pareto front and the recommendation against brute-force references."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from approxkit.config import Config
from approxkit.explore.model import Goal, VersionResult, decide
from approxkit.explore.pareto import pareto_front
from approxkit.explore.records import VerdictRecord
from approxkit.explore.summary import Metrics

coords = st.integers(0, 6).map(lambda i: i / 4)  # few distinct values: ties are common
points = st.lists(st.tuples(coords, coords), max_size=25)


def dominated(p: tuple[float, float], q: tuple[float, float]) -> bool:
    """q dominates p."""
    return q[0] <= p[0] and q[1] <= p[1] and q != p


@given(points)
def test_front_is_exactly_the_non_dominated_points(pts: list[tuple[float, float]]) -> None:
    expected = [i for i, p in enumerate(pts) if not any(dominated(p, q) for q in pts)]
    assert pareto_front(pts) == expected


def metrics(cost: float, error: float, failed: float) -> Metrics:
    return Metrics(
        split="train", n_cases=4, n_timed=4, repeats=3, speedup=1 / cost, speedup_interval=None,
        mean_case_speedup=None, seconds_exact=1.0, seconds_approx=cost, energy_saving=1 - cost,
        energy_saving_interval=None, joules_exact=1.0, joules_approx=cost, mean_error=error,
        max_error=error, pct_degraded=0.0, pct_failed=failed, fallbacks=0,
    )


versions = st.lists(
    st.tuples(
        st.integers(1, 12).map(lambda i: i / 8),  # cost relative to exact: 0.125 .. 1.5
        coords,  # mean error
        st.sampled_from([0.0, 0.0, 25.0]),  # % failed
        st.booleans(),  # rejected by a constraint
    ),
    max_size=15,
)


@settings(max_examples=80)
@given(versions, st.one_of(st.none(), coords))
def test_decide_matches_brute_force(rows: list[tuple[float, float, float, bool]], budget: float | None) -> None:
    goal = Goal("energy", max_error=budget, max_failed=0.0)
    results = [
        VersionResult(
            Config({f"m.f:s{i}": "modulo:0.5"}), metrics(cost, error, failed),
            verdicts=(VerdictRecord("check", not rejected, "why"),),
        )
        for i, (cost, error, failed, rejected) in enumerate(rows)
    ]
    decide(results, goal)
    allowed = [(c, e) for c, e, _, rejected in rows if not rejected] + [(1.0, 0.0)]
    for v, (cost, error, failed, rejected) in zip(results, rows, strict=True):
        on_front = not rejected and not any(dominated((cost, error), q) for q in allowed)
        assert v.on_front == on_front
        assert not (rejected and v.recommended)
    eligible = [
        (c, e) for c, e, f, rejected in rows
        if not rejected and c < 1 and f == 0 and budget is not None and e <= budget
    ]  # without an error bound nothing is recommended
    chosen = [v for v in results if v.recommended]
    if not eligible:
        assert chosen == []
    else:
        assert len(chosen) == 1
        best = min(eligible)
        assert (round(1 - (chosen[0].train.energy_saving or 0.0), 9), chosen[0].train.mean_error) == (
            round(best[0], 9), best[1])
