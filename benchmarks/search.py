"""Greedy search against the full grid on a workload with three sites, at the same error bounds.

    .venv/bin/python benchmarks/search.py

The workload is `approxkit.examples.blur` (two perforable offset loops of 7 iterations and a
precision site): its grid with the default levels is 11 x 11 x 4 - 1 = 483 versions. The grid
is measured once; greedy is run separately (its own measurements, planned from the hotspots
as profile plans it: levels that skip the same iterations at the real trip count measured
once) at each error bound. The
target (issue 12): greedy reaches >= 90 % of the grid's best saving at the same bound with
<= 1/5 of the grid's evaluations. "greedy's pick in the grid" is the saving the grid measured
for the config greedy recommends: the same measurements, so noise does not favour either.
Energy is the model meter's estimate (CPU time x a stated power): the machine is shared.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from results import record

from approxkit.examples import blur
from approxkit.explore import explore
from approxkit.explore.model import Goal, decide

BOUNDS = (0.005, 0.01, 0.02)
SETTINGS = {"repeats": 3, "min_window_s": 0.005, "meter": "model", "report_on": "front"}


def saving(version: object) -> float | None:
    return None if version is None else version.train.energy_saving  # type: ignore[attr-defined]


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        grid = explore(blur.workload, strategy="grid", store=Path(tmp) / "grid.sqlite", **SETTINGS)
    rows = []
    ok = True
    for bound in BOUNDS:
        goal = Goal("energy", bound, 0.0)
        decide(grid.versions, goal, grid.space)
        best = grid.recommended
        with tempfile.TemporaryDirectory() as tmp:
            greedy = explore(blur.workload, strategy="greedy", max_error=bound, min_share=0.0,
                             store=Path(tmp) / "greedy.sqlite", **SETTINGS)
        pick = greedy.recommended
        in_grid = None if pick is None else grid.version(pick.config)
        grid_saving, greedy_saving = saving(best), saving(pick)
        pick_in_grid = saving(in_grid)
        share = None if not grid_saving or pick_in_grid is None else pick_in_grid / grid_saving
        evals = len(greedy.versions) / len(grid.versions)
        ok = ok and share is not None and share >= 0.9 and evals <= 0.2
        rows.append({
            "max error": bound,
            "grid versions": len(grid.versions),
            "grid best saving": grid_saving,
            "grid best": "-" if best is None else str(best.config).replace("approxkit.examples.blur.", ""),
            "greedy versions": len(greedy.versions),
            "greedy saving": greedy_saving,
            "greedy's pick in the grid": pick_in_grid,
            "of grid best": share,
            "evaluations vs grid": evals,
        })
        print(rows[-1], flush=True)
    record("search", rows, {
        "workload": "approxkit.examples.blur:workload", "settings": SETTINGS,
        "formats": {"grid best saving": ".3f", "greedy saving": ".3f",
                    "greedy's pick in the grid": ".3f", "of grid best": ".2f",
                    "evaluations vs grid": ".3f"},
        "target": ">= 0.90 of the grid's best saving with <= 0.2 of its evaluations",
        "met": ok,
    })
    print("target met" if ok else "target NOT met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
