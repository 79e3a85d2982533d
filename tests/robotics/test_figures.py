"""The reproduction's figures draw what the results say: bars per measured rate, every series in
a legend outside the data, markers for starts, goals and collisions, captions for provenance."""

import matplotlib.pyplot as plt
import pytest
from matplotlib.container import BarContainer, ErrorbarContainer

from robotics.planning.maps import warehouse
from robotics.reproduce import figures, paper, style
from robotics.reproduce.results import (
    CaseRun,
    PipelineRun,
    RobotPath,
    StageCost,
    Table1,
    Table1Row,
    Table2Row,
)

SOURCE = "estimated: model, 4.0 W per hardware thread (default)"


def row(rate, speedup, longer=0.0, failed=0.0):
    return Table1Row(level=f"open_scan=modulo:{rate}", rate=rate, speedup=speedup,
                     speedup_low=speedup * 0.9, speedup_high=speedup * 1.1,
                     speedup_vs_fastest=speedup / 2, pct_longer=longer, pct_failed=failed,
                     mean_increase_pct=0.0, energy_saving=None, work_ratio=1.5, fallbacks=0)


def table(variant, speedups, **kw):
    rows = tuple(row(r, s, **kw) for r, s in speedups.items())
    return Table1(variant, "warehouse", ("site",), rows, 0.02, 2.0, 0.01, 24, 3, SOURCE)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def bars(ax):
    return {c.get_label(): [p.get_height() for p in c.patches] for c in ax.containers
            if isinstance(c, BarContainer)}


def legend_texts(legend):
    return [t.get_text() for t in legend.get_texts()]


def below(legend, ax):
    """The legend's box lies under the axes' box (so it covers no data)."""
    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    return legend.get_window_extent(renderer).y1 <= ax.get_window_extent(renderer).y0


def test_speedup_bars_sit_at_the_measured_rates_with_every_series_in_a_legend_below():
    tables = [table("textbook", {0.5: 0.8, 0.75: 0.6}), table("tuned", {0.5: 1.2, 0.75: 0.9})]
    fig = figures.speedup_figure(tables)
    (ax,) = fig.axes
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.5", "0.75"]
    drawn = bars(ax)
    assert drawn["textbook A*, vs its own exact"] == pytest.approx([0.8, 0.6])
    assert drawn["textbook A*, vs the fastest exact A*"] == pytest.approx([0.4, 0.3])
    assert drawn["tuned A*, vs its own exact"] == pytest.approx([1.2, 0.9])
    assert drawn["paper (its A*)"] == pytest.approx([paper.TABLE1[0.5][0], paper.TABLE1[0.75][0]])
    assert "tuned A*, vs the fastest exact A*" not in drawn  # the tuned A* is the fastest
    legend = ax.get_legend()
    assert set(legend_texts(legend)) == {*drawn, "exact speed (1×)"}
    assert below(legend, ax)
    assert "energy" not in ax.get_title() and "estimated" not in ax.get_title()
    assert any(SOURCE in t.get_text() for t in fig.texts)  # the meter in the caption


def test_error_panels_show_longer_paths_and_failures_per_rate():
    tables = [table("textbook", {0.5: 1, 0.8: 1}, longer=12.5), table("tuned", {0.5: 1, 0.8: 1}, failed=88.0)]
    fig = figures.error_figure(tables)
    longer, failed = fig.axes[:2]
    assert bars(longer)["textbook A*"] == pytest.approx([12.5, 12.5])
    assert bars(failed)["tuned A*"] == pytest.approx([88.0, 88.0])
    assert bars(failed)["paper"] == pytest.approx([paper.TABLE1[0.5][2], paper.TABLE1[0.8][2]])
    assert legend_texts(longer.get_legend()) == ["paper", "textbook A*", "tuned A*"]
    assert below(longer.get_legend(), longer)


def t2(variant, scene, rate, colliding, n=30, failed=0):
    return Table2Row(variant, scene, rate, n, colliding, 100 * colliding / n, 0.1 + colliding / n,
                     failed, colliding == 0 and failed == 0)


def test_collision_bars_mark_zero_and_unplanned_and_whisker_to_the_bound():
    rows = [t2("textbook", "room", 0.6, 5), t2("textbook", "room", 0.8, 0),
            t2("tuned", "warehouse", 0.6, 0, failed=30), t2("tuned", "warehouse", 0.8, 3, failed=10)]
    fig = figures.collision_figure(rows)
    (ax,) = fig.axes
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.6", "0.8"]
    drawn = bars(ax)
    assert drawn["textbook A*, room"] == pytest.approx([100 * 5 / 30, 0.0])
    assert drawn["tuned A*, warehouse"] == pytest.approx([0.0, 10.0])
    assert drawn["paper (warehouse)"] == pytest.approx([paper.TABLE2[0.6], paper.TABLE2[0.8]])
    words = [t.get_text() for t in ax.texts]
    assert words.count("no plan") == 1 and words.count("0") == 1
    assert set(legend_texts(ax.get_legend())) == set(drawn) and below(ax.get_legend(), ax)
    # whisker tops: to the 95 % bound, none where the planner lost every path (no rate to bound)
    tops = [[seg[1][1] for seg in c.lines[2][0].get_segments()] for c in ax.containers
            if isinstance(c, ErrorbarContainer)]
    assert tops == [pytest.approx([100 * (0.1 + 5 / 30), 10.0]), pytest.approx([0.0, 20.0])]


def case(rate, cell=None, t=None, error=""):
    paths = () if error else (
        RobotPath("robot1", ((4, 5), (4, 6), (4, 7)), ((4, 5), (4, 7))),
        RobotPath("robot2", ((8, 2), (5, 2), (4, 6)), ((8, 2), (5, 2), (4, 6))))
    return CaseRun("paper-warehouse", "textbook", rate, paths,
                   {} if error else {"robot1": 2, "robot2": 2}, (), t, cell, error=error)


def test_case_panels_mark_starts_goals_stops_and_the_collision_or_its_absence():
    runs = [case(0.0), case(0.75, cell=(4, 6), t=2), case(0.8, error="no path")]
    fig = figures.case_figure(warehouse(), runs, "The paper's warehouse case", paper_t=17)
    exact, colliding, lost = fig.axes[:3]
    markers = [(line.get_marker(), tuple(line.get_xdata()), tuple(line.get_ydata()))
               for line in exact.get_lines()]
    assert ("s", (5,), (4,)) in markers and ("*", (7,), (4,)) in markers  # robot1: start, goal
    assert ("o", (2,), (5,)) in markers  # robot2's stop on the way
    assert exact.get_xlabel() == figures.NO_COLLISION  # under the map, covering no path
    ring = [line for line in colliding.get_lines() if line.get_markersize() >= 18]
    assert [(tuple(r.get_xdata()), tuple(r.get_ydata())) for r in ring] == [((6,), (4,))]
    assert colliding.get_xlabel().startswith("collision at t=2, cell (4, 6)")
    assert lost.get_xlabel() == "could not plan: no path"
    labels = legend_texts(fig.legends[0])
    assert labels == ["robot1", "robot2", "start", "goal", "stop on the way", "first collision"]


def test_a_perforated_case_without_collision_cites_the_papers():
    fig = figures.case_figure(warehouse(), [case(0.75)], "case", paper_t=17)
    assert fig.axes[0].get_xlabel() == f"{figures.NO_COLLISION} (the paper reports one at t=17)"


def test_figures_save_as_pngs(tmp_path):
    path = style.save(figures.speedup_figure([table("textbook", {0.5: 0.8})]), tmp_path / "f.png")
    assert path.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


def test_a_caption_beside_a_figure_legend_becomes_its_title():
    with style.styled():
        fig, axes = style.new_figure(ncols=2)
        for ax in axes:
            ax.bar([0, 1], [1, 2], label="stage")
        style.legend_below(fig, axes[0].get_legend_handles_labels()[0])
        style.caption(fig, "Energy: estimated")
    assert fig.legends[0].get_title().get_text() == "Energy: estimated"
    assert not fig.texts  # no second text at the bottom to collide with the legend
    (ax,) = style.new_figure()[1]
    style.caption(ax.figure, "alone")
    assert [t.get_text() for t in ax.figure.texts] == ["alone"]


def pipeline_run(robots, stages, conflicts=0, exact_method="lazy"):
    return PipelineRun(fleet=f"warehouse-{robots}", map="warehouse", robots=robots, seed=1,
                       config="{}", repeats=3, stages=tuple(StageCost(*s) for s in stages),
                       exact_cost=1000, approx_cost=1012, exact_makespan=90, approx_makespan=91,
                       exact_conflicts=0, approx_conflicts=conflicts, exact_conflicts_before=2,
                       approx_conflicts_before=3, energy_source=SOURCE, exact_method=exact_method)


def test_pipeline_bars_stack_each_stage_exact_beside_recommended_with_the_meter_below():
    small = pipeline_run(50, [("cost matrix", 0.1, 0.8, 0.02, 0.2), ("planning", 0.05, 0.2, 0.05, 0.2)])
    big = pipeline_run(1000, [("cost matrix", 1.0, 8.0, 0.2, 2.0), ("planning", 0.5, 2.0, 0.5, 2.0)],
                       conflicts=1, exact_method="verified")
    fig = figures.pipeline_figure([small, big])
    first, second = fig.axes
    assert [t.get_text() for t in first.get_xticklabels()] == ["exact (lazy)", "recommended"]
    # each panel names its own baseline, the faster exact pipeline on that fleet
    assert [t.get_text() for t in second.get_xticklabels()] == ["exact (verified)", "recommended"]
    drawn = bars(second)
    assert drawn["cost matrix"] == pytest.approx([8.0, 2.0])
    assert drawn["planning"] == pytest.approx([2.0, 2.0])
    planning = next(c for c in second.containers if c.get_label() == "planning")
    assert [p.get_y() for p in planning.patches] == pytest.approx([8.0, 2.0])  # stacked on the matrix
    assert first.get_title() == ("50 robots: 2.5× less energy\n"
                                 "seed 1: path cost +1.20%, 0 collisions")
    assert second.get_title().startswith("1,000 robots: 2.5× less energy") and "1 collision" in second.get_title()
    (legend,) = fig.legends
    assert legend_texts(legend) == ["cost matrix", "planning"]
    assert SOURCE in legend.get_title().get_text()  # the meter, under the panels
    assert below(legend, first)
