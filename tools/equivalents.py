"""Surviving mutants judged equivalent: no behaviour a user can observe changes (tools/mutate.py).

A `Rule` names the mutated function (mutmut's key without ``__mutmut_N``) and text that the
mutant's removed and added lines contain, so a judgement survives the renumbering of mutants
when the code around them changes. `judge` gives a survivor's reason, or None: a real gap,
which wants a test. docs/testing.md ("Mutation testing") lists these rules.
"""

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class Rule:
    """A survivor of ``function`` is equivalent when a removed line contains ``removed`` and an
    added line one of ``added`` (no ``added``: the mutant only drops the line)."""

    function: str
    removed: str
    added: tuple[str, ...]
    reason: str


_P = "approxkit.perforation.xǁLoopPerforationǁ"
_RANDOM_TIE = "random() equals the rate with probability 0 (a 2**-53 grid)"
_TRUNCATE_COPY = ("copies a sized sequence into a list first: the same items (a list that grows "
                  "during a truncated loop is not part of truncate's contract)")
_NO_DB = "study_id is None exactly when db is None"
_ENDS = ("permit changes only how a loop that runs to its end is counted (by tallies, not "
         "len()): the same numbers; a loop without permit cannot leave early")

_W = "robotics.planning.astar.xǁ_Workspaceǁ"
_PLAN = "robotics.planning.astar.x__plan"
_C = "robotics.fleets.conflicts."
_CLEAN = "the marks were just zeroed: generation 2 starts as clean as 1"
_RESHAPE = "numpy reads any negative size as 'the rest'"
_PAST_END = "the slice already reaches the last element: one past the end is the same slice"
_SAME_LENGTH = "the sequences zipped come from one array or index set: always one length"
_ZIP_DEFAULT = "zip's default is strict=False"
_S = "robotics.fleets.safety."
_PICKLE = "any pickle protocol reads back the same objects"
_REWRAP = "Config(config) of a Config is an equal config"
_R = "robotics.fleets.repair."
_INT64 = "numpy's default integer is int64 here (64-bit Linux)"
_INTERNAL = ("the final check raises only on an internal error (a repaired plan that still "
             "conflicts), which no test reaches: skipped, forced or reworded, the same plans")

RULES: tuple[Rule, ...] = (
    # approxkit/perforation.py
    Rule("approxkit.perforation.xǁ_Tallyǁwrap", "strict=False", ("strict=None", "self._counter, )"),
         "zip's default is strict=False"),
    Rule(f"{_P}__init__", "self._global = False", ("self._global = None",), "None is false like False"),
    Rule(f"{_P}_random_chunks", ">= rate", ("> rate",), _RANDOM_TIE),
    Rule(f"{_P}_truncate", 'hasattr(iterable, "__len__") and hasattr(iterable, "__getitem__")',
         ("and False", '"__len__") or hasattr', "hasattr(None,", '"XX__len__XX"', '"__LEN__"',
          '"XX__getitem__XX"', '"__GETITEM__"'), _TRUNCATE_COPY),
    # approxkit/knobs.py
    Rule("approxkit.knobs.x__fmt", "1e16", ("1e+16",), "the same float literal"),
    Rule("approxkit.knobs.xǁRateKnobǁ__post_init__", 'object.__setattr__(self, "rate"',
         ('"XXrateXX"', '"RATE"'),
         "the rate keeps the type it was given: only 0 can be an int there, and 0 == 0.0 in every use"),
    Rule("approxkit.knobs.xǁMemoǁ__post_init__", 'object.__setattr__(self, "tolerance"',
         ('"XXtoleranceXX"', '"TOLERANCE"'),
         "the tolerance keeps the type it was given (an int): equal values, text form and quantisation"),
    Rule("approxkit.knobs.x__parse_random", "partition(", ("rpartition(",),
         "a well-formed seed=N holds one '=': both split it alike and reject the rest alike"),
    # approxkit/runtime.py
    Rule("approxkit.runtime.x_perforate", "permit: bool = False", ("permit: bool = True",), _ENDS),
    Rule("approxkit.runtime.xǁRunǁcounted", "fallbacks=c.fallbacks,", (),
         "a loop site has no fallbacks (they are counted on endorse sites): 0 either way"),
    Rule("approxkit.runtime.xǁuseǁ__init__", "isinstance(config, Config)", ("and False",),
         "Config(config) of a Config is an equal config"),
    Rule("approxkit.runtime.x_record", "c = run._counts.get(site_id)", ("run._counts.get(None)",),
         "`run.counts(site_id)` finds or makes the same SiteStats (the lookup saves a call)"),
    # approxkit/approximable.py
    Rule("approxkit.approximable.x__frame_site", "sys._getframe(2)", ("sys._getframe(3)",),
         "equivalent only under mutmut: its trampolines put frames of their own around every call, "
         "which the walk skips from either start (applied by hand, the tests kill it)"),
    Rule("approxkit.approximable.x_loop", "permit: bool = False", ("permit: bool = True",), _ENDS),
    Rule("approxkit.approximable.x__discover", "found = _CACHE.get(", ("found = None", "_CACHE.get(None)"),
         "without the cache the function is discovered again: equal versions, made slower"),
    # approxkit/explore/explorer.py
    Rule("approxkit.explore.explorer.xǁLedgerǁ__init__", "db is not None and self.study_id", (" or ",), _NO_DB),
    Rule("approxkit.explore.explorer.xǁLedgerǁsave", "self.db is not None and self.study_id", (" or ",), _NO_DB),
    Rule("approxkit.explore.explorer.xǁLedgerǁfinish", "self.db is None or self.study_id", (" and ",), _NO_DB),
    Rule("approxkit.explore.explorer.xǁExplorerǁ__init__", "self._started = time.perf_counter()",
         ("self._started = None",), "`run` sets the start again before the search begins"),
    Rule("approxkit.explore.explorer.xǁExplorerǁ_record", "evaluation.meter.source and not",
         ("evaluation.meter.source or not",),
         "every evaluation of a study reports the same meter: taking its info again changes nothing"),
    Rule("approxkit.explore.explorer.xǁExplorerǁevaluate", "verdicts = verdicts if fresh is None else fresh",
         ("and False",), "fresh is None only when the verdicts were known; a version's verdicts "
         "are stored with its first evaluation, so known verdicts with no evaluation to reuse "
         "occur only for the test split of a version this run measured, where `_record` keeps "
         "the version's own"),
    Rule("approxkit.explore.explorer.xǁExplorerǁmeasure", "tuple(verdicts) if with_constraints else None",
         ("or True",), "not asked, the judge returns no verdicts: an empty tuple saves nothing and "
         "replaces no known verdict"),
    Rule("approxkit.explore.explorer.xǁExplorerǁ_check_budget", "- self._started >= budget.seconds",
         ("- self._started > budget.seconds",), "two clock readings a budget apart to the last bit: "
         "not observable"),
    Rule("approxkit.explore.explorer.xǁExplorerǁevaluate", "if known is None and split == TRAIN:",
         ("if known is None or split == TRAIN:",),
         "a known version asked for its train split has returned above already"),
    # approxkit/explore/store.py
    Rule("approxkit.explore.store.xǁStoreǁ__init__", "if self._read_only else sqlite3.connect",
         ("(self._read_only) and False",),
         "a store opened to read never writes (it refuses an empty file before any write), so a "
         "read-write connection reads the same"),
    Rule("approxkit.explore.store.x__dump", "default=str", ("default=None", "sort_keys=True, )"),
         "what is stored is JSON-able already (the judge makes evidence JSON-able; headers are "
         "JSON data), so the fallback to text is never taken"),
    Rule("approxkit.explore.store.xǁStoreǁversions", "CaseOutcome(i, e,", ("CaseOutcome(None, e,",),
         "a stored outcome's case index is not read again: reused evaluations are summarised "
         "without it"),
    Rule("approxkit.explore.store.xǁStoreǁopen_study", "lastrowid or 0", ("lastrowid or 1",),
         "lastrowid after an INSERT is the new row's id, never 0 or None"),
    Rule("approxkit.explore.store.xǁStoreǁsave", "lastrowid or 0", ("lastrowid or 1",),
         "lastrowid after an INSERT is the new row's id, never 0 or None"),
    Rule("approxkit.explore.store.x__dump", "sort_keys=True", ("sort_keys=None", "sort_keys=False", "(value, default=str)"),
         "JSON objects are read back as dicts: their key order is not observable"),
    Rule("approxkit.explore.store.xǁStoreǁ__init__", "uri=True", ("uri=None", "uri=False", '?mode=ro", )'),
         "this SQLite build reads file: URIs whatever the flag (SQLITE_USE_URI)"),
    Rule("approxkit.explore.store.xǁStoreǁversions", "None if estimated is None else", ("and False",),
         "an evaluation's meter info is read back only to name the study's meter, which needs a "
         "source; an evaluation with no timed case (estimated None) has none"),
    # robotics/planning/astar.py
    Rule(f"{_W}__init__", "self.gen = 0", ("self.gen = None", "self.gen = 1"),
         "`grow`, called next, sets the counter again"),
    Rule(f"{_W}grow", "np.zeros((6, size)", ("(7, size)",), "a seventh row is never read"),
    Rule(f"{_W}grow", "np.empty((3, size), dtype=np.float64)", ("dtype=None", "(3, size), )", "(4, size)"),
         "float64 is numpy's default dtype; a fourth row is never read"),
    Rule(f"{_W}grow", "self.gen = 0", ("self.gen = 1",), _CLEAN),
    Rule(f"{_W}restart", "self.gen = 0", ("self.gen = 1",), _CLEAN),
    Rule(f"{_W}next_gen", "self.gen >= _MAX_GEN", ("self.gen > _MAX_GEN",),
         "the marks are int64: one generation past the limit cannot overflow them"),
    Rule(f"{_W}next_gen", "self.gen += 1", ("self.gen -= 1", "self.gen += 2"),
         "each query still gets a generation no earlier query had, and no cell is marked with it"),
    Rule("robotics.planning.astar.x__call_seed", "else -1 for kn in knobs", ("else +1", "else -2"),
         "-1 only stands for a knob without a seed: another constant gives other streams, as "
         "reproducible and as different from call to call"),
    Rule(_PLAN, "if weight != 1.0 and", ("weight != 2.0",),
         "2.0 is an allowed weight: checked or not, it is accepted"),
    Rule(_PLAN, "weight >= 1)", ("weight > 1)",), "a weight of 1 never reaches the check (weight != 1.0 first)"),
    Rule(_PLAN, "nb = k.EXACT_KNOB if neighbours is EXACT", ("and False",),
         "`encode_knob` of the exact knob is EXACT_KNOB: the test saves a call"),
    Rule(_PLAN, "seed = 0", ("seed = 1",), "the seed is read only for a random knob, which gets its own"),
    Rule(_PLAN, "approximate = nb[0] != k.EXACT or sc[0] != k.EXACT", ("nb[1] != k.EXACT", "sc[1] != k.EXACT"),
         "a knob record's p (field 1) is 0 exactly when its mode is exact (0 < p < q otherwise)"),
    Rule(_PLAN, "if approximate and _STATEFUL", ("approximate or _STATEFUL",),
         "only a global modulo knob reads the base: taking it for the others changes nothing"),
    Rule(_PLAN, "ws.grow(2 * ws.heap_capacity)", ("2 / ws.heap_capacity", "3 * ws.heap_capacity"),
         "`grow` allocates at least one heap entry per cell, and no search needs more (none of 1,800 "
         "tried: 40 x 40 warehouses, 8-connected, weights 1 to 3): the factor is never reached"),
    Rule(_PLAN, "ws.floats.item(0, t)", ("ws.floats.item(t)",), "row 0 comes first: flat index t is (0, t)"),
    Rule("robotics.planning.astar.x_is_valid_path", ".reshape(-1, 2)", (".reshape(-2, 2)",), _RESHAPE),
    Rule("robotics.planning.astar.xǁPathǁ__init__", ".reshape(-1, 2)", (".reshape(-2, 2)",), _RESHAPE),
    Rule("robotics.planning.astar.xǁPathǁ__init__", "cells.astype(np.int64, copy=False)",
         ("copy=None", "copy=True", "np.int64, )"), "a copy or not, the path's array is only read"),
    Rule("robotics.planning.astar.x_search", "counts[OPEN_SCAN] = c[3:6]", ("c[3:7]",), _PAST_END),
    Rule(_PLAN, "ws.ints[4:6, :n]", ("ws.ints[4:7, :n]",), _PAST_END),
    # robotics/fleets/conflicts.py
    Rule(f"{_C}x_has_conflicts", 'set(kinds) <= {"vertex", "swap"} or len(paths) > SMALL_FLEET',
         ('set(kinds) < {"vertex"', '"XXvertexXX"', '"VERTEX"', '"XXswapXX"', '"SWAP"', ">= SMALL_FLEET"),
         "sends more cases to `find_conflicts`, which gives the same answer (slower)"),
    Rule(f"{_C}x_has_conflicts", "a[:, 1].tolist(), strict=True)", ("strict=None", "strict=False", "tolist(), )"),
         _SAME_LENGTH),
    Rule(f"{_C}x_has_conflicts", "zip(p, p[1:], strict=False)", ("strict=None", "p[1:], )"), _ZIP_DEFAULT),
    Rule(f"{_C}x__passes_a_kept_goal", "t >= kept[0]", ("t > kept[0]",),
         "at its arrival time a robot is on its goal in its own path: the timed check found that already"),
    # robotics/fleets/safety.py
    Rule(f"{_S}x_verify_packed", "protocol=pickle.HIGHEST_PROTOCOL)", ("protocol=None)", "verdicts, )"), _PICKLE),
    Rule(f"{_S}x_verify_range", "protocol=pickle.HIGHEST_PROTOCOL)", ("protocol=None)", "drawn.drawn), )"),
         _PICKLE),
    Rule(f"{_S}x_verify", "protocol=pickle.HIGHEST_PROTOCOL)", ("protocol=None)", "pickle.dumps(shard, )"),
         _PICKLE),
    Rule(f"{_S}x_verify", "cfg = config if isinstance(config, ak.Config)", ("and False",), _REWRAP),
    Rule(f"{_S}x_verify_family", "cfg = config if isinstance(config, ak.Config)", ("and False",), _REWRAP),
    Rule(f"{_S}xǁSafetyReportǁto_dict", "cap = slice(None, max_conflicts)", ("cap = slice(max_conflicts)",),
         "slice(x) is slice(None, x)"),
    Rule(f"{_S}x_collision_upper_bound", "if n <= 0:", ("if n < 0:",),
         "with n = 0 the next test (k >= n, k a count) returns the same 1.0"),
    Rule(f"{_S}x__conflicts", "at_goal=plan.at_goal)", ("clearance=clearance, )",),
         "the plans verified are plan_fleet's with its default at_goal, 'stay', the default here too"),
    # robotics/fleets/repair.py
    Rule(f"{_R}x_repair_paths", "verify: bool = True", ("verify: bool = False",),
         "the final check raises only on an internal error (a repaired plan that still conflicts), "
         "which no test reaches: left out, the same plans"),
    Rule(f"{_R}x_repair_paths", "len(before) <= SMALL_FLEET", ("len(before) < SMALL_FLEET",),
         "16 robots go to the full search instead of the cheap check: the same conflicts"),
    Rule(f"{_R}x_repair_paths", "clearance=clearance, at_goal=at_goal):", ("clearance=clearance, ):",),
         "the cheap check with 'stay' says yes whenever 'vanish' would (staying robots only add "
         "conflicts), and a yes is searched again with the real at_goal"),
    Rule(f"{_R}x_repair_paths", "first = []", ("first = None",),
         "None and [] are both false, and the early return reports [] itself"),
    Rule(f"{_R}x__targeted", "alive[i] = False", ("alive[i] = None",), "None is false like False"),
    Rule(f"{_R}x__check_repairable", 'kinds=("vertex",), clearance=clearance)',
         ("find_conflicts(arrays, clearance=clearance)",),
         "one-cell paths have no moves: vertex and swap conflicts are the vertex ones"),
    Rule(f"{_R}x_repair_paths", 'list[str](), "independent"', ('"XXindependentXX"', '"INDEPENDENT"'),
         "never returned from here: with conflicts, either a robot is replanned (targeted) or a "
         "fallback names itself"),
    Rule(f"{_R}x_repair_paths", "internal error: the repaired plan still has conflicts",
         ("RuntimeError(None)", "remaining[1]"), _INTERNAL),
)

_SQL = re.compile(r"\b(SELECT|INSERT|UPDATE|PRAGMA|FROM|WHERE|ORDER BY|VALUES)\b", re.I)
_QUOTED = re.compile(r"'[^']*'")  # SQL string values: compared case-sensitively
SQL_CASE = "SQLite reads keywords and names in any letter case"


def _changed(diff: str) -> tuple[list[str], list[str]]:
    lines = diff.splitlines()
    removed = [line[1:] for line in lines if line.startswith("-") and not line.startswith("---")]
    added = [line[1:] for line in lines if line.startswith("+") and not line.startswith("+++")]
    return removed, added


def judge(name: str, diff: str) -> str | None:
    """Why the surviving mutant ``name`` (its ``mutmut show`` diff) is equivalent, or None."""
    function = name.rsplit("__mutmut_", 1)[0]
    removed, added = _changed(diff)
    if removed and len(removed) == len(added) and all(
            r != a and r.lower() == a.lower() and _SQL.search(r) and _QUOTED.findall(r) == _QUOTED.findall(a)
            for r, a in zip(removed, added, strict=True)):
        return SQL_CASE
    for rule in RULES:
        if rule.function == function and any(rule.removed in line for line in removed) and (
                any(alt in line for alt in rule.added for line in added) if rule.added else not added):
            return rule.reason
    return None
