"""The study plot draws versions as categories, labels the Pareto points, and keeps one legend
of every series below the panels."""

from __future__ import annotations

import matplotlib.pyplot as plt

from approxkit.explore.study import explore
from approxkit.render.labels import version_label
from approxkit.render.plots import study_figure
from tests.approxkit import workloads_fixture as fx

FAST = {"repeats": 2, "min_window_s": 1e-4, "meter": fx.CountingMeter()}


def test_versions_are_categories_with_labelled_pareto_points() -> None:
    study = explore(fx.counting, levels=["modulo:0.2", "modulo:0.6"], max_error=0.31, **FAST)
    fig = study_figure(study)
    try:
        gain, err, front = fig.axes[0], fig.axes[1], fig.axes[2]
        labels = [version_label(study, v) for v in study.versions]
        assert [t.get_text() for t in gain.get_xticklabels()] == labels
        assert [t.get_text() for t in err.get_xticklabels()] == labels
        (bars,) = gain.containers[:1]
        assert [p.get_height() for p in bars.patches] == [v.speedup for v in study.versions
                                                          if v.speedup is not None]
        for ax in fig.axes:
            if ax is not front:  # no line joins one version to the next
                assert all(line.get_linestyle() in ("None", "--") for line in ax.get_lines())
        annotated = {t.get_text() for t in front.texts}
        measured = {version_label(study, v) for v in study.versions
                    if v.train.mean_error is not None and study.goal.cost(v.train) is not None}
        assert measured <= annotated and "exact" in annotated
        (legend,) = fig.legends
        texts = {t.get_text() for t in legend.get_texts()}
        assert {"speedup (bar: 95 % interval)", "energy saving (%)", "mean error", "% degraded",
                "% failed", "Pareto front (with exact)", "recommended"} <= texts
        assert "estimated: test counter of work units" in legend.get_title().get_text()
        assert "estimated" not in fig.get_suptitle()
    finally:
        plt.close(fig)


def test_a_study_of_one_version_says_so_in_the_singular() -> None:
    from rich.console import Console

    from approxkit.render.table import study_table

    one = explore(fx.fragile_workload, levels=["modulo:0.5"], **FAST)
    console = Console(width=200, record=True)
    console.print(study_table(one))
    text = console.export_text()
    assert len(one.versions) == 1
    assert "1 version," in text and "1 versions" not in text
