"""What a reproduction found, in a few sentences: the headline results and where the files are.

`headlines` is shared by the top of report.md and the terminal summary `approxkit reproduce`
ends with, so both say the same thing.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from robotics.reproduce import paper
from robotics.reproduce.results import Reproduction, Table1, families
from robotics.wording import plural

#: figure key -> what the figure shows (the terminal summary lists each figure with it)
FIGURE_TITLES = {
    "speedup": "speedup of perforated A* by rate",
    "errors": "longer paths and failures by rate",
    "collisions": "fleets that collide by rate",
    "paper-warehouse": "the paper's warehouse case, exact and perforated",
    "paper-room": "the paper's room case, exact and perforated",
    "pipeline": "where a fleet's energy goes, per stage, exact and recommended",
}


def span(values: Sequence[float], fmt: str) -> str:
    """``0.51–0.82×`` for a range, ``0.82×`` when all values print the same."""
    low, high = format(min(values), fmt), format(max(values), fmt)
    return low if low == high else f"{low}–{high}"


def _speed(t: Table1) -> str | None:
    speedups = [r.speedup for r in t.rows if r.rate is not None and r.speedup is not None]
    if not speedups:
        return None
    rates = [r.rate for r in t.rows if r.rate is not None]
    faster = sum(1 for s in speedups if s > 1)
    verdict = ("slower than exact at every rate" if faster == 0 else
               f"faster than exact at {faster} of {len(speedups)} rates")
    return (f"Speed: perforated {t.variant} A* on the paper's warehouse ran at "
            f"{span(speedups, '.2f')}× the speed of its exact version at rates "
            f"{span(rates, 'g')} ({verdict}); the paper reports "
            f"{span([p[0] for p in paper.TABLE1.values()], 'g')}×.")


def _safety(r: Reproduction) -> str | None:
    rows = [t for t in r.table2 if t.variant == "textbook"]
    if not rows:
        return None
    parts = []
    for scene in dict.fromkeys(t.scene for t in rows):
        pcts = [t.pct_colliding for t in rows if t.scene == scene]
        parts.append(f"{span(pcts, '.1f')} % of {scene} fleets")
    rates = [t.rate for t in rows]
    rejected = sum(1 for t in r.table2 if not t.accepted)
    return (f"Safety: textbook A* perforated at {span(rates, 'g')} made "
            f"{' and '.join(parts)} collide that never collide exactly; the verifier rejected "
            f"{rejected} of {plural(len(r.table2), 'config')} tried.")


def _control(r: Reproduction) -> str | None:
    if not r.fleet_aware and not r.controlled:
        return None
    text = "Controlled approximation:"
    if r.controlled:
        left = sum(c.conflicts_after for c in r.controlled)
        text += (f" repair left {plural(left, 'conflict')} in "
                 f"{plural(sum(c.n_scenarios for c in r.controlled), 'repaired fleet plan')}")
    for fa in r.fleet_aware:
        saving = (f"saved {100 * fa.saving:.0f} % of planning time" if fa.saving >= 0 else
                  f"took {100 * -fa.saving:.0f} % more planning time than exact")
        text += (f"{';' if r.controlled else ''} fleet-aware levels on the large warehouse "
                 f"{saving} with {fa.test_colliding} of {fa.test_scenarios} test fleets colliding")
    return text + "."


def _fleet_energy(r: Reproduction) -> str | None:
    if not r.pipeline:
        return None
    shares = [max(s.exact_j for s in run.stages) / run.total.exact_j for run in r.pipeline]
    biggest = {max(run.stages, key=lambda s: s.exact_j).name for run in r.pipeline}
    sizes = ", ".join(f"{run.robots:,}" for run in r.pipeline)
    groups = families(r.pipeline, r.pipeline_fleets)
    every = [run for group in groups for run in group.runs]
    collisions = sum(run.approx_conflicts for run in every)
    rise = [100 * run.cost_increase for run in every]
    cost = (f"total path cost {span(rise, '.1f')} % higher" if min(rise) >= 0 else
            f"total path cost changed by {span(rise, '+.1f')} %")
    savings = ", ".join(f"{group.saving:.1f}×" for group in groups)
    fleets = min(len(group.runs) for group in groups)
    median = f" (median of {plural(fleets, 'test fleet')} per size)" if fleets > 1 else ""
    return (f"Fleet energy: in warehouse fleets of {sizes} robots the "
            f"{' / '.join(sorted(biggest))} took {span([100 * x for x in shares], '.0f')} % of "
            f"the exact task pipeline's energy; approximating it used {savings} less energy "
            f"for the whole pipeline than the fastest exact one{median}, {cost}, "
            f"{plural(collisions, 'collision')} after repair.")


def headlines(r: Reproduction) -> list[str]:
    """The results a reader should take away, one sentence each (those measured so far)."""
    speed = next((_speed(t) for t in r.table1 if t.variant == "textbook"), None)
    return [line for line in (speed, _safety(r), _control(r), _fleet_energy(r)) if line]


def duration(seconds: float) -> str:
    """``48 s``, ``1 min 14 s``."""
    minutes, secs = divmod(round(seconds), 60)
    return f"{minutes} min {secs} s" if minutes else f"{secs} s"


def terminal_summary(r: Reproduction, out: Path) -> list[str]:
    """The lines `approxkit reproduce` ends with: where everything is, then the headlines."""
    total = sum(r.stage_seconds.values())
    lines = [f"Reproduction done in {duration(total)} ({r.settings.name} run, seed {r.settings.seed}).",
             f"  report   {out / 'report.md'}"]
    for i, (key, name) in enumerate(r.figures.items()):
        lines.append(f"  {'figures' if i == 0 else '':7}  {out / name}  ({FIGURE_TITLES.get(key, key)})")
    lines += [f"  JSON     {out / 'results.json'}",
              f"  study    {out / 'study.sqlite'}  (re-render: approxkit report {out / 'study.sqlite'})",
              "Headline results:"]
    lines += [f"  - {line}" for line in headlines(r)]
    return lines
