"""report.md: our measured tables beside the paper's, and what differs and why."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from robotics.reproduce import paper, pipeline
from robotics.reproduce.results import CaseRun, Reproduction, Table1, Table2Row
from robotics.reproduce.summary import FIGURE_TITLES, duration, headlines
from robotics.wording import plural


def _x(v: float | None, digits: int = 2) -> str:
    return "–" if v is None else f"{v:.{digits}f}×"


def _pct(v: float | None, digits: int = 0) -> str:
    return "–" if v is None else f"{v:.{digits}f} %"


def saving(v: float | None, suffix: str = "") -> str:
    """A saving as a reader takes it: ``63 %``, or for a loss ``none, 1.6× exact`` (never −60 %)."""
    if v is None:
        return "–"
    if v >= 0:
        return f"{100 * v:.0f} %{suffix}"
    ratio = 1 - v
    return f"none, {ratio:.2f}× exact{suffix}" if ratio < 1.1 else f"none, {ratio:.1f}× exact{suffix}"


def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def table1_section(t: Table1, with_paper: bool) -> str:
    rows: list[tuple[str, ...]] = []
    for r in t.rows:
        p = paper.TABLE1.get(r.rate) if with_paper and r.rate is not None else None
        interval = ("" if r.speedup_low is None or r.speedup_high is None
                    else f" [{r.speedup_low:.2f}, {r.speedup_high:.2f}]")
        ours = (_x(r.speedup) + interval, _x(r.speedup_vs_fastest),
                "–" if r.work_ratio is None else f"{r.work_ratio:.2f}", _pct(r.pct_longer),
                _pct(r.pct_failed), _pct(r.mean_increase_pct, 1),
                saving(r.energy_saving))
        if with_paper:
            rows.append((r.level, f"{p[0]}×" if p else "–", *ours[:3],
                         f"{p[1]} %" if p else "–", ours[3], f"{p[2]} %" if p else "–", *ours[4:]))
        else:
            rows.append((r.level, *ours))
    header: tuple[str, ...] = ("version", "our speedup vs own exact [95 % CI]", "vs fastest exact",
                               "work ratio", "% longer", "% fail", "E_p", "energy saving")
    if with_paper:
        header = ("version", "paper speedup", *header[1:4], "paper % longer", "our % longer",
                  "paper % fail", "our % fail", "E_p", "energy saving")
    return (f"### {t.variant} A* on the {t.scene} (sites {', '.join(f'`{s}`' for s in t.sites)})\n\n"
            f"{t.n_cases} test queries, {t.repeats} interleaved timing sweeps. Exact {t.variant} A*: "
            f"{t.exact_ms_per_query:.3f} ms per query, work ratio {t.exact_work_ratio:.2f}; fastest "
            f"exact (tuned) A*: {t.fastest_exact_ms_per_query:.3f} ms. Energy: {t.energy_source}.\n\n"
            + _table(header, rows))


def _verdict(t: Table2Row) -> str:
    """The verifier's verdict in words, with the reason (collisions, or robots it could not plan)."""
    if t.accepted:
        return "accepted"
    reasons = []
    if t.n_colliding:
        reasons.append(f"{plural(t.n_colliding, 'fleet')} collide" + ("s" if t.n_colliding == 1 else ""))
    if t.n_failed:
        reasons.append(f"could not plan {t.n_failed} of {t.n_scenarios}"
                       + ("" if t.n_colliding else ": the perforated loop lost paths"))
    return "**rejected**: " + ", ".join(reasons)


def _collisions(t: Table2Row) -> str:
    if t.n_failed == t.n_scenarios:
        return "– (nothing planned)"
    return f"{t.pct_colliding:.1f} % ({t.n_colliding}/{t.n_scenarios})"


def _case_outcome(c: CaseRun) -> str:
    if c.error:
        return f"could not plan: {c.error}"
    return ", ".join(f"{k} {v} steps" for k, v in c.lengths.items())


def _stage_table(r: Reproduction) -> str:
    rows = [(name, f"{seconds:.1f}") for name, seconds in r.stage_seconds.items()]
    return _table(("stage", "seconds"), [*rows, ("**total**", f"**{sum(r.stage_seconds.values()):.1f}**")])


def markdown(r: Reproduction) -> str:
    s = r.settings
    estimated = any(t.energy_source.startswith("estimated") for t in r.table1) or "estimated" in r.meter
    parts = [
        "# Reproduction: Approximate Computing for Robotic path planning (Barua)",
        f"Produced by `approxkit reproduce{' --quick' if s.name == 'quick' else ''}` "
        f"({s.name} run, seed {s.seed}) on {r.machine.get('cpu', 'this machine')}, "
        f"{r.machine.get('cpus', '?')} CPUs, in {duration(sum(r.stage_seconds.values()))}. "
        f"Energy meter: {r.meter}. "
        "Every energy number here is labelled with where it came from; on a machine without RAPL "
        "it is an estimate from CPU time and a stated power model, never a measurement.",
        "## Headline results",
        "\n".join(f"- {line}" for line in headlines(r)),
        "## Table 1: perforation rate, speedup, longer paths, failures",
        "Columns: the speedup of each version against its own planner's exact version (median "
        "over the timing sweeps, 95 % interval in brackets) and against the fastest exact planner "
        "(the tuned A*); the **work ratio**, expansions divided by the cells of the returned path "
        "(a search must at least expand the cells of the path it returns, so 1.00 is the lower "
        "bound on work); the % of queries whose path is longer than the exact one and the % "
        "where A* found no path; **E_p**, the paper's path-length error: the mean relative "
        "increase in path length, (approximate − exact) / exact, over the queries that found a "
        "path; and the energy saving against exact (\"none, 1.6× exact\" when the version "
        "used more energy than exact: 1.6 times as much).",
        *[table1_section(t, with_paper=True) for t in r.table1],
        "### Beyond the paper: the same planners on a larger warehouse, with the heuristic weight",
        "On the paper's 22 × 24 warehouse a query costs microseconds, most of it the fixed cost of a "
        "query (checking the cells, building the path, the endorse check), so no approximation of "
        "the search can pay for itself there. On a 64 × 160 warehouse the search dominates; the "
        "heuristic weight (weighted A*, cost ≤ w × optimal) is the knob that removes work.",
        *[table1_section(t, with_paper=False) for t in r.table1_large],
        "## Table 2: collisions of robots planned with perforated A*",
        "Fleet scenarios whose exact independent plans (by both planners) are collision-free: "
        + ", ".join(f"{k}: {v['scenarios']} scenarios (drawn {v['drawn']})" for k, v in r.families.items())
        + ". A collision is a vertex or swap conflict absent from the exact plans. The bound is the "
        "exact one-sided 95 % Clopper–Pearson upper bound on the per-scenario collision probability.",
        _table(("planner", "scene", "rate", "paper % collisions", "our % collisions", "95 % bound",
                "could not plan", "verifier"),
               [(t.variant, t.scene, f"{t.rate}", f"{paper.TABLE2.get(t.rate, '–')} %" if t.scene == "warehouse" else "–",
                 _collisions(t), "–" if t.n_failed == t.n_scenarios else f"{100 * t.upper95:.1f} %",
                 str(t.n_failed), _verdict(t)) for t in r.table2]),
        "A config is also rejected when robots cannot be planned under it at all (the tuned "
        "A*'s perforated neighbour loop loses paths): a plan that does not exist cannot be "
        "certified safe, so a 0 % collision rate there is not a pass.",
        "## The paper's two cases, exact and at rate 0.75",
        _table(("case", "planner", "rate", "path lengths", "first collision", "conflicts (all kinds)"),
               [(c.case, c.variant, "exact" if c.rate == 0 else f"{c.rate}",
                 _case_outcome(c),
                 "none" if c.first_collision_t is None else f"t={c.first_collision_t} at {c.first_collision_cell}",
                 str(len(c.conflicts))) for c in r.cases]),
        f"The paper reports, at 0.75: warehouse collision at t={paper.WAREHOUSE_CASE['t']} "
        f"({paper.WAREHOUSE_CASE['note']}); room: {paper.ROOM_CASE['note']} at t={paper.ROOM_CASE['t']}.",
        "## Controlled approximation (beyond the paper)",
        "### Repair: plan approximately, verify, replan only the conflicting robots",
        "Conflicts before repair count every conflict of the approximate plans; the exact "
        "plans' own conflicts are given beside them (on the paper's scenes there are none by "
        "construction; the large warehouse's fleets of 4 to 16 robots are drawn without that "
        "filter). After repair no plan has a conflict. Savings are against exact independent "
        "planning, and against exact planning repaired the same way (the fair comparison when "
        "the exact plans collide too).",
        _table(("scenes", "planner", "level", "scenarios", "robots", "exact conflicts",
                "conflicts before", "robots repaired", "robots lost", "conflicts after",
                "path steps vs exact", "saving, unrepaired", "saving, repaired",
                "saving vs exact + repair", "energy saving, repaired"),
               [(c.scene, c.variant, c.level.rpartition(":")[2] if "=" not in c.level else c.level.split(":", 2)[-1],
                 str(c.n_scenarios), str(c.n_robots), str(c.exact_conflicts), str(c.conflicts_before),
                 str(c.robots_repaired), str(c.robots_lost), str(c.conflicts_after),
                 f"{c.cost_change_pct:+.1f} %", saving(c.time_saving_unrepaired),
                 saving(c.time_saving), saving(c.time_saving_vs_exact_repaired),
                 saving(c.energy_saving, " (estimated)" if estimated else "")) for c in r.controlled]),
        "### Fleet-aware levels: a level per scenario class, chosen on training scenarios",
        *[_table(("class", "chosen level", "test saving", "test scenarios colliding"),
                 [(cls, _level(str(d["level"])), saving(d["saving"]),
                   f"{d['colliding']}/{d['scenarios']}") for cls, d in sorted(
                       fa.class_savings.items(), key=lambda kv: _fleet_size(kv[0]))])
          + f"\n\nPer-class policy ({fa.variant} A*, large warehouse): planning-time saving "
          f"{saving(fa.saving)}, {fa.test_colliding} of {fa.test_scenarios} test scenarios "
          f"collide (95 % bound {100 * fa.upper95:.1f} %). Best uniform level "
          f"({_level(fa.uniform_level)}): saving {saving(fa.uniform_saving)}, "
          f"{plural(fa.uniform_test_colliding, 'test scenario')} collide."
          for fa in r.fleet_aware],
        pipeline.markdown(r.pipeline, r.pipeline_safety, r.pipeline_fleets),
        "## Figures",
        "\n\n".join(f"![{FIGURE_TITLES.get(k, k)}]({v})\n\n*{_sentence(FIGURE_TITLES.get(k, k))}.*"
                     for k, v in r.figures.items()),
        "## Stage times",
        _stage_table(r),
        "## Where our numbers differ from the paper's, and why",
        DIFFERENCES,
    ]
    return "\n\n".join(parts) + "\n"


def _sentence(text: str) -> str:
    return text[:1].upper() + text[1:]


def _level(config: str) -> str:
    """``robotics.astar.astar:weight=value:2`` -> ``weight=value:2`` (the site's label is enough)."""
    return ", ".join(part.rpartition(".astar:")[2] for part in config.split(", "))


def _fleet_size(scenario_class: str) -> int:
    """``large-warehouse-12`` -> 12, so classes sort by fleet size, not as text."""
    tail = scenario_class.rpartition("-")[2]
    return int(tail) if tail.isdigit() else 0


DIFFERENCES = """\
- **Speedups.** The paper does not say which loop it perforated nor how its A* kept its open
  list. We perforate the textbook A*'s open-list scan, the only loop whose perforation keeps
  finding paths (perforating a 4-connected neighbour loop loses the path in most queries, as
  the tuned A*'s rows show). Our exact planners are compiled kernels, so fixed per-query costs
  (validation, path building, the endorse check) weigh more than in the paper's A*, and a
  perforated scan that picks a worse node expands more nodes: both shrink our speedups.
  The speedup against the fastest exact planner shows what perforation is worth once A* is
  implemented well: the tuned A* already comes close to the lower bound on work, so there is
  little left for perforation to remove.
- **Longer paths and failures.** Perforating the scan changes the order of expansion but A*
  still closes every node it needs, so paths are found; they are longer only when the goal is
  picked before a cheaper route is finished. The paper's Table 1 is on ~20 cases (steps of
  5 %); ours are on the number of queries stated, so single cases move our percentages less.
- **Collisions.** Our scenarios are restricted to those whose exact plans are collision-free,
  so every collision counted is one the approximation caused; the paper's Table 2 does not say
  how its scenarios were drawn. Our rates of collision differ with the map: the paper's
  warehouse is known only from its figure.
- **Energy.** Without RAPL the energy saving is an estimate proportional to CPU time (the
  model meter); on a RAPL machine the same command reports measured joules.
"""
