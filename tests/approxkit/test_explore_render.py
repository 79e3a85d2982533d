"""Renderers on studies with several sites, rejected versions and unmeasurable ones."""

from __future__ import annotations

import io
from pathlib import Path

from rich.console import Console

from approxkit.explore.explorer import ProgressEvent
from approxkit.explore.study import explore
from approxkit.render.cli_output import ProgressBar
from approxkit.render.jsonfmt import study_to_dict
from approxkit.render.plots import plot_study
from approxkit.render.table import recommendation_text, study_table
from tests.approxkit import workloads_fixture as fx

FAST = {"repeats": 2, "min_window_s": 1e-4, "meter": fx.CountingMeter()}


def text_of(renderable: object) -> str:
    console = Console(width=200, record=True)
    console.print(renderable)
    return console.export_text()


def test_multi_site_study_renders_short_labels_and_a_plot(tmp_path: Path) -> None:
    study = explore(fx.counting, levels=["modulo:0.2", "modulo:0.6"], max_error=0.31, **FAST)
    table = text_of(study_table(study))
    assert "a=modulo:0.2, b=modulo:0.6" in table
    assert "estimated: test counter of work units" in table
    assert "cannot pay" not in table  # no version has a note: neither the column nor its legend
    assert "★" in table and "recommended under max error 0.31 (chosen on the 2 train cases): b=modulo:0.6" in recommendation_text(study)
    png = plot_study(study, tmp_path / "multi.png")
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_rejected_and_failed_versions_render(tmp_path: Path) -> None:
    study = explore(fx.fragile_workload, levels=["modulo:0.2", "modulo:0.6", "modulo:0.8"], **FAST)
    table = text_of(study_table(study))
    assert table.count("REJECTED at_most_half") == 2
    rows = {v["label"].rpartition("=")[2]: v for v in study_to_dict(study)["versions"]}
    assert rows["modulo:0.8"]["train"]["speedup"] is None  # every case raised: nothing timed
    assert rows["modulo:0.8"]["train"]["failure_examples"][0].startswith("RuntimeError")
    png = plot_study(study, tmp_path / "fragile.png")
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_the_progress_bar_says_up_to_for_a_total_that_is_only_an_upper_bound() -> None:
    """Without a terminal a plain line reports progress: "1 of up to 336" while greedy's total
    is its cap, "3/5" once the total is known; the rich bar's total is indeterminate meanwhile."""
    out = io.StringIO()
    bar = ProgressBar(Console(file=out, force_terminal=False, width=200))
    with bar:
        bar.update(ProgressEvent(1, 336, "s=modulo:0.5", "train", finished=True, bound=True))
        assert bar._progress.tasks[0].total is None
        assert "(up to 336 evaluations)" in bar._progress.tasks[0].description
        bar.update(ProgressEvent(5, 5, "done", "test", finished=True))
        assert bar._progress.tasks[0].total == 5
    lines = [line for line in out.getvalue().splitlines() if line.startswith("approxkit:")]
    assert lines == ["approxkit: 1 of up to 336 evaluations (train), last measured s=modulo:0.5",
                     "approxkit: 5/5 evaluations (test), last measured done"]
