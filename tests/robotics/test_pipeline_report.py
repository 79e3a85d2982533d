"""The fleet-energy report says, from the numbers, whether each target is met and, where the
saving falls short, which stages hold it back."""

from __future__ import annotations

from types import SimpleNamespace

from robotics.fleets.tasks import STAGES
from robotics.reproduce.pipeline import EXACT, family_table, fastest_exact, held_back, markdown
from robotics.reproduce.results import PipelineRun, StageCost


def run(robots: int, exact_j: list[float], approx_j: list[float], cost: int,
        **baseline: object) -> PipelineRun:
    stages = tuple(StageCost(name, 1.0, e, 1.0, a)
                   for name, e, a in zip(STAGES, exact_j, approx_j, strict=True))
    return PipelineRun(fleet="f", map="m", robots=robots, seed=0, config="{}", repeats=3,
                       stages=stages, exact_cost=1000, approx_cost=cost, exact_makespan=1,
                       approx_makespan=1, exact_conflicts=0, approx_conflicts=0,
                       exact_conflicts_before=0, approx_conflicts_before=0, energy_source="x",
                       **baseline)  # type: ignore[arg-type]


def test_a_missed_saving_names_the_assignment_the_stages_after_it_and_the_bound_they_set() -> None:
    # exact 10 J; recommended 0.5 + 0.1 J assignment + 0.6 J after it (repair 0.4 J): 8.3x
    text = held_back(run(1000, [9.0, 0.2, 0.2, 0.2, 0.2, 0.2], [0.5, 0.1, 0.1, 0.05, 0.4, 0.05],
                         1005))
    assert "Target ≥ 10× less energy than the fastest exact pipeline: **missed** (8.3×)" in text
    assert "of the recommended 1.200 J the assignment still takes 0.600 J (50 %)" in text
    assert "after it 0.600 J (50 %; the largest, the repair, 0.400 J)" in text
    assert "at most 16.7×" in text
    assert "Target ≤ 1% more path cost: met" in text


def test_met_targets_say_so_and_sizes_without_a_target_give_only_the_cost() -> None:
    text = held_back(run(200, [9.0, 0.2, 0.2, 0.2, 0.2, 0.2], [0.5, 0.1, 0.1, 0.05, 0.4, 0.05],
                         1011))
    assert "Target ≥ 5× less energy than the fastest exact pipeline: met (8.3×)." in text
    assert "holds it back" not in text
    assert "Target ≤ 1% more path cost: **missed**" in text
    assert "less energy" not in held_back(run(50, [1.0] * 6, [1.0] * 6, 1000))


def test_the_baseline_is_the_exact_pipeline_with_the_least_median_energy() -> None:
    def runs(*joules: float | None, seconds: float = 1.0) -> list[SimpleNamespace]:
        return [SimpleNamespace(joules=j, seconds=seconds) for j in joules]

    assert set(EXACT) == {"lazy", "verified"}
    # the median decides, not the minimum or the first run
    plans = {"lazy": runs(1.0, 5.0, 5.0), "verified": runs(4.0, 4.0, 0.5), "approx": runs(0.1)}
    assert fastest_exact(plans) == "verified"  # type: ignore[arg-type]
    plans["verified"] = runs(6.0, 6.0, 0.5)
    assert fastest_exact(plans) == "lazy"  # type: ignore[arg-type]
    # a meter that measures time only: seconds decide
    plans = {"lazy": runs(None, None, seconds=2.0), "verified": runs(None, None, seconds=3.0)}
    assert fastest_exact(plans) == "lazy"  # type: ignore[arg-type]


def test_the_section_names_the_baseline_and_what_each_exact_pipeline_cost() -> None:
    text = markdown([run(200, [9.0, 0.2, 0.2, 0.2, 0.2, 0.2], [0.5, 0.1, 0.1, 0.05, 0.4, 0.05],
                         1005, exact_method="verified",
                         exact_by_method={"lazy": 14.0, "verified": 10.0})], None)
    assert ("Exact here is the fastest exact pipeline, the verified one (lazy 14.000 J, "
            "verified 10.000 J).") in text


def test_with_other_test_fleets_the_targets_are_judged_on_their_median_saving_and_mean_cost() -> None:
    stages = [9.0, 0.2, 0.2, 0.2, 0.2, 0.2]  # exact 10 J
    first = run(1000, stages, [0.5, 0.1, 0.1, 0.05, 0.4, 0.05], 1005)  # 8.3x
    better = [run(1000, stages, [0.3, 0.1, 0.1, 0.05, 0.1, 0.05], cost)  # 14.3x
              for cost in (1000, 1008)]
    text = held_back(first, better)
    # the median of 8.3x, 14.3x, 14.3x meets the target although the first fleet alone does not
    assert ("Target ≥ 10× less energy than the fastest exact pipeline (median of 3 test fleets): "
            "met (14.3×).") in text
    assert ("Target ≤ 1% more path cost (mean of the test fleets): met (+0.43%; above 1% on 0 of 3 "
            "fleets, at most +0.80%).") in text
    worse = run(1000, stages, [0.5, 0.1, 0.1, 0.05, 0.4, 0.05], 1012)
    text = held_back(first, [worse, worse])
    assert "(median of 3 test fleets): **missed** (8.3×)" in text
    assert "(mean of the test fleets): met (+0.97%; above 1% on 2 of 3 fleets, at most +1.20%)" in text
    text = held_back(worse, [worse, worse])
    assert "**missed** (+1.20%; above 1% on 3 of 3 fleets, at most +1.20%)" in text


def test_the_family_table_gives_each_fleet_and_the_median() -> None:
    stages = [9.0, 0.2, 0.2, 0.2, 0.2, 0.2]
    runs = [run(200, stages, [a, 0.1, 0.1, 0.05, 0.4, 0.05], cost)
            for a, cost in ((0.5, 1005), (0.3, 990), (1.75, 1000))]
    table = family_table(runs)
    lines = table.splitlines()
    assert len(lines) == 2 + 3 + 1
    assert lines[2].startswith("| 0 | lazy | 10.000 | 1.200 | 8.3× | +0.50% | 0 |")
    assert lines[-1] == ("| **median** | | | | **8.3×** (4.1–10.0×) | mean -0.17%, max +0.50% "
                         "| 0 |")
    # the section shows it under the size's per-stage table, only where there are other fleets
    text = markdown(runs[:1], None, runs[1:])
    assert table in text and "first 3 seeded test fleets of 200 robots" in text
    assert "seeded test fleets" not in markdown(runs[:1], None)
