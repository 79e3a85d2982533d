"""The reproduction's figures, after the paper's Figures 5, 9-10 and 14, in `style`'s conventions.

Each ``*_figure`` builds a matplotlib `Figure` from the results (tests read what it draws);
`style.save` writes it as a PNG.
"""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from robotics.planning.grid import GridMap
from robotics.reproduce import paper, style
from robotics.reproduce.results import CaseRun, PipelineRun, Table1, Table2Row
from robotics.reproduce.style import Series
from robotics.wording import plural

NO_COLLISION = "no collision in our layout"


def _rates(tables: Sequence[Table1]) -> list[float]:
    return sorted({row.rate for t in tables for row in t.rows if row.rate is not None})


def _by_rate(t: Table1, value: str, rates: Sequence[float]) -> list[float | None]:
    rows = {row.rate: row for row in t.rows if row.rate is not None}
    return [None if r not in rows else getattr(rows[r], value) for r in rates]


def speedup_figure(tables: Sequence[Table1]) -> Figure:
    """Speedup at each perforation rate measured: the paper's, and ours against the planner's
    own exact version and against the fastest exact A*."""
    rates = _rates(tables)
    series = [Series("paper (its A*)", [paper.TABLE1.get(r, (None,))[0] for r in rates],
                     style.PAPER, hatch="///")]
    for t in tables:
        lows, highs = _by_rate(t, "speedup_low", rates), _by_rate(t, "speedup_high", rates)
        series.append(Series(
            f"{t.variant} A*, vs its own exact", _by_rate(t, "speedup", rates), style.colour(t.variant),
            interval=[None if low is None or high is None else (low, high)
                      for low, high in zip(lows, highs, strict=True)]))
        if t.variant != "tuned":  # the tuned A* is the fastest exact: the same bars again
            series.append(Series(f"{t.variant} A*, vs the fastest exact A*",
                                 _by_rate(t, "speedup_vs_fastest", rates),
                                 style.LIGHT.get(t.variant, style.PAPER)))
    with style.styled():
        fig, (ax,) = style.new_figure(width=7.5, height=4.2)
        style.grouped_bars(ax, [f"{r:g}" for r in rates], series)
        style.reference_line(ax, 1.0, "exact speed (1×)")
        ax.set_xlabel("perforation rate (fraction of the loop's iterations skipped)")
        ax.set_ylabel("speedup (×, median over timing sweeps)")
        ax.set_title("Speedup of perforated A* on the paper's warehouse")
        style.legend_below(ax, ncol=3)
        t = tables[0]
        style.caption(fig, f"Whiskers: 95 % interval of our speedup against its own exact version. "
                           f"{t.n_cases} test queries, {t.repeats} interleaved timing sweeps per "
                           f"version. Energy meter of this run: {t.energy_source}.")
    return fig


def error_figure(tables: Sequence[Table1]) -> Figure:
    """% queries with a longer path and % where A* found none, per rate (Figures 5b and 14a)."""
    rates = _rates(tables)
    with style.styled():
        fig, axes = style.new_figure(ncols=2, width=10.5, height=4.0, sharey=False)
        for ax, index, value, what in ((axes[0], 1, "pct_longer", "queries with a longer path (%)"),
                                       (axes[1], 2, "pct_failed", "queries where A* found no path (%)")):
            series = [Series("paper", [paper.TABLE1.get(r, (None, None, None))[index] for r in rates],
                             style.PAPER, hatch="///")]
            series += [Series(f"{t.variant} A*", _by_rate(t, value, rates), style.colour(t.variant))
                       for t in tables]
            style.grouped_bars(ax, [f"{r:g}" for r in rates], series)
            ax.set_xlabel("perforation rate")
            ax.set_ylabel(what)
            ax.set_ylim(0, 100)
            ax.set_title(what[0].upper() + what[1:].replace(" (%)", ""))
        style.legend_below(axes[0], ncol=len(tables) + 1)
        fig.suptitle("Quality of perforated A* on the paper's warehouse")
        style.caption(fig, f"{tables[0].n_cases} test queries per rate; the paper's ~20 cases "
                           "give steps of 5 %.")
    return fig


def unplanned(row: Table2Row) -> bool:
    """The planner lost every fleet's path: no collision rate, so neither bar nor whisker."""
    return row.n_failed == row.n_scenarios


def collision_figure(rows: Sequence[Table2Row]) -> Figure:
    """% fleet scenarios with a collision per rate and scene (the paper's Table 2, Figure 14b),
    whiskers to the 95 % upper bound; a version that could not plan at all is marked so."""
    rates = sorted({r.rate for r in rows})
    groups = list(dict.fromkeys((r.variant, r.scene) for r in sorted(rows, key=lambda r: (r.variant, r.scene))))
    series = [Series("paper (warehouse)", [paper.TABLE2.get(r) for r in rates], style.PAPER, hatch="///")]
    marks: list[tuple[int, int, str, float]] = []  # (series, rate index, word, height)
    for i, (variant, scene) in enumerate(groups):
        mine = {r.rate: r for r in rows if (r.variant, r.scene) == (variant, scene)}
        for j, rate in enumerate(rates):
            row = mine.get(rate)
            if row is not None and unplanned(row):
                marks.append((i + 1, j, "no plan", 0.0))
            elif row is not None and row.n_colliding == 0:
                marks.append((i + 1, j, "0", 100 * row.upper95))
        base = style.colour(variant)
        shade = base if scene == "warehouse" else style.LIGHT.get(variant, base)
        series.append(Series(
            f"{variant} A*, {scene}",
            [None if r not in mine else mine[r].pct_colliding for r in rates], shade,
            hatch=None if scene == "warehouse" else "..",
            upper=[None if r not in mine or unplanned(mine[r]) else 100 * mine[r].upper95
                   for r in rates]))
    with style.styled():
        fig, (ax,) = style.new_figure(width=7.5, height=4.2)
        bars = style.grouped_bars(ax, [f"{r:g}" for r in rates], series)
        for i, j, word, top in marks:
            style.mark(ax, bars[i][j], word, top)
        ax.set_xlabel("perforation rate")
        ax.set_ylabel("fleet scenarios with a collision (%)")
        ax.set_title("Fleets that collide under perforated A* (their exact plans never do)")
        style.legend_below(ax, ncol=3)
        sizes = ", ".join(f"{scene} {n}" for scene, n in
                          dict.fromkeys((r.scene, r.n_scenarios) for r in rows))
        style.caption(fig, "Whiskers: one-sided 95 % Clopper–Pearson upper bound on the collision "
                           f"probability. Scenarios per scene: {sizes}. \"0\": no fleet collided; "
                           "\"no plan\": the planner lost every fleet's path (rejected, not safe).")
    return fig


def case_figure(grid: GridMap, runs: Sequence[CaseRun], title: str, paper_t: int | None = None) -> Figure:
    """Each run's paths on the map: starts (squares), goals (stars), stops on the way (circles),
    and the first collision circled with its time, or a note that none occurs (with the time
    the paper reports one, ``paper_t``, for the perforated runs)."""
    with style.styled(**{"axes.grid": False}):
        fig, axes = style.new_figure(ncols=len(runs), width=4.3 * len(runs), height=4.6)
        robots: dict[str, str] = {}
        for ax, run in zip(axes, runs, strict=True):
            ax.imshow(grid.blocked, cmap="Greys", origin="upper", vmin=0, vmax=1.6)
            for k, robot in enumerate(run.paths):
                c = robots.setdefault(robot.name, style.ROBOTS[k % len(style.ROBOTS)])
                ax.plot([p[1] for p in robot.cells], [p[0] for p in robot.cells], "-", color=c, lw=2)
                (r0, c0), (rg, cg) = robot.waypoints[0], robot.waypoints[-1]
                ax.plot([c0], [r0], "s", color=c, ms=8, mec="black", mew=0.8)
                ax.plot([cg], [rg], "*", color=c, ms=14, mec="black", mew=0.8)
                stops = robot.waypoints[1:-1]
                if stops:
                    ax.plot([w[1] for w in stops], [w[0] for w in stops], "o", mfc="white",
                            mec=c, mew=2, ms=7)
            label = "exact" if run.rate == 0 else f"perforated at rate {run.rate:g}"
            ax.set_title(f"{run.variant} A*, {label}")
            ax.set_xticks([])
            ax.set_yticks([])
            if run.first_collision_cell is not None:  # circled on the map, said under it
                row, col = run.first_collision_cell
                ax.plot([col], [row], "o", ms=18, mfc="none", mec=style.COLLISION, mew=2.5)
                ax.set_xlabel(f"collision at t={run.first_collision_t}, cell "
                              f"{run.first_collision_cell} (circled)", color=style.COLLISION)
            else:  # under the map, where it covers no path
                note = f"could not plan: {run.error}" if run.error else NO_COLLISION
                if run.rate and paper_t is not None and not run.error:
                    note += f" (the paper reports one at t={paper_t})"
                ax.set_xlabel(note)
        handles = [Line2D([], [], color=c, lw=2, label=name) for name, c in robots.items()]
        handles += [Line2D([], [], ls="none", marker="s", color="#666666", mec="black", label="start"),
                    Line2D([], [], ls="none", marker="*", ms=11, color="#666666", mec="black", label="goal"),
                    Line2D([], [], ls="none", marker="o", mfc="white", mec="#666666", mew=2,
                           label="stop on the way")]
        if any(run.first_collision_cell is not None for run in runs):
            handles.append(Line2D([], [], ls="none", marker="o", ms=11, mfc="none",
                                  mec=style.COLLISION, mew=2, label="first collision"))
        style.legend_below(fig, handles, ncol=len(handles))
        fig.suptitle(title)
    return fig


def pipeline_figure(runs: Sequence[PipelineRun]) -> Figure:
    """Where a fleet's energy goes: energy per stage stacked, the fastest exact pipeline (its
    assignment named under its bar) beside the recommended one, one panel per fleet size (each
    panel its own scale)."""
    with style.styled():
        fig, axes = style.new_figure(ncols=len(runs), width=2.6 * len(runs) + 1.2, height=4.4)
        for ax, run in zip(axes, runs, strict=True):
            bottom = [0.0, 0.0]
            for k, s in enumerate(run.stages):
                height = [s.exact_j, s.approx_j]
                ax.bar([0, 1], height, bottom=bottom, color=style.OTHERS[k % len(style.OTHERS)],
                       width=0.6, edgecolor="white", linewidth=0.5, label=s.name)
                bottom = [b + h for b, h in zip(bottom, height, strict=True)]
            ax.set_xticks([0, 1], [f"exact ({run.exact_method})", "recommended"])
            ax.set_title(f"{run.robots:,} robots: {run.energy_ratio:.1f}× less energy\n"
                         f"seed {run.seed}: path cost {run.cost_increase:+.2%}, "
                         f"{plural(run.approx_conflicts, 'collision')}")
        axes[0].set_ylabel("energy per run (J)")
        style.legend_below(fig, ncol=min(len(runs[0].stages), 6))
        fig.suptitle("Where a fleet's energy goes, per stage of the task pipeline")
        style.caption(fig, f"Each size's first test fleet. Energy: {runs[0].energy_source}; "
                           f"medians of {plural(runs[0].repeats, 'interleaved run')} per "
                           "version.")
    return fig
