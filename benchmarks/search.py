"""Greedy search against the full grid on workloads with three sites, at the same error bounds.

    .venv/bin/python benchmarks/search.py

Workloads: `approxkit.examples.blur` (two perforable offset loops of 7 iterations and a
precision site; 11 x 11 x 4 - 1 = 483 versions with the default levels) and
`approxkit.examples.density` (a perforable sample loop, a memo and a param: 11 x 4 x 4 - 1 =
175 versions). Each grid is measured once; greedy is run separately (its own measurements,
planned from the hotspots as profile plans it) at each error bound. The target (issue 12):
greedy reaches >= 90 % of the grid's best saving at the same bound with <= 1/5 of the grid's
evaluations. "greedy's pick in the grid" is the saving the grid measured for the config greedy
recommends: the same measurements, so noise does not favour either. Energy is the model meter's
estimate (CPU time x a stated power): the machine is shared.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from results import record

from approxkit.examples import blur, density
from approxkit.explore import explore
from approxkit.explore.model import Goal, Study, VersionResult, decide
from approxkit.workload import Workload

#: (workload, its module's prefix dropped from config labels, error bounds)
CASES = (
    (blur.workload, "approxkit.examples.blur.", (0.005, 0.01, 0.02)),
    (density.workload, "approxkit.examples.density.", (0.01, 0.02, 0.04)),
)
SETTINGS = {"repeats": 3, "min_window_s": 0.005, "meter": "model", "report_on": "front"}


def saving(version: VersionResult | None) -> float | None:
    return None if version is None else version.train.energy_saving


def measured(workload: Workload, strategy: str, **options: object) -> Study:
    with tempfile.TemporaryDirectory() as tmp:
        return explore(workload, strategy=strategy, store=Path(tmp) / f"{strategy}.sqlite",
                       **SETTINGS, **options)  # type: ignore[arg-type]


def rows_of(workload: Workload, prefix: str, bounds: tuple[float, ...]) -> list[dict]:
    grid = measured(workload, "grid")
    rows = []
    for bound in bounds:
        decide(grid.versions, Goal("energy", bound, 0.0), grid.space)
        best = grid.recommended
        greedy = measured(workload, "greedy", max_error=bound, min_share=0.0)
        pick = greedy.recommended
        pick_in_grid = saving(None if pick is None else grid.version(pick.config))
        grid_saving = saving(best)
        share = None if not grid_saving or pick_in_grid is None else pick_in_grid / grid_saving
        rows.append({
            "workload": workload.name,
            "max error": bound,
            "grid versions": len(grid.versions),
            "grid best saving": grid_saving,
            "grid best": "-" if best is None else str(best.config).replace(prefix, ""),
            "greedy versions": len(greedy.versions),
            "greedy saving": saving(pick),
            "greedy's pick": "-" if pick is None else str(pick.config).replace(prefix, ""),
            "greedy's pick in the grid": pick_in_grid,
            "of grid best": share,
            "evaluations vs grid": len(greedy.versions) / len(grid.versions),
        })
        print(rows[-1], flush=True)
    return rows


def main() -> int:
    rows = [row for workload, prefix, bounds in CASES for row in rows_of(workload, prefix, bounds)]
    ok = all(r["of grid best"] is not None and r["of grid best"] >= 0.9
             and r["evaluations vs grid"] <= 0.2 for r in rows)
    record("search", rows, {
        "workloads": [f"approxkit.examples.{w.name}:workload" for w, _, _ in CASES],
        "settings": SETTINGS,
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
