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
_FAST_OFF = ("switches the fast path off: the general path keeps the same iterations and counts "
             "them with C-level tallies (slower, same numbers)")
_RANDOM_TIE = "random() equals the rate with probability 0 (a 2**-53 grid)"
_TRUNCATE_COPY = ("copies a sized sequence into a list first: the same items (a list that grows "
                  "during a truncated loop is not part of truncate's contract)")
_NO_DB = "study_id is None exactly when db is None"
_ENDS = ("permit changes only how a loop that runs to its end is counted (by tallies, not "
         "len()): the same numbers; a loop without permit cannot leave early")

RULES: tuple[Rule, ...] = (
    # approxkit/perforation.py
    Rule("approxkit.perforation.xǁ_Tallyǁwrap", "strict=False", ("strict=None", "self._counter, )"),
         "zip's default is strict=False"),
    Rule(f"{_P}__init__", "else 0.0", ("else 1.0",),
         "`_rate` is read only for global modulo and random knobs, which are rate knobs"),
    Rule(f"{_P}__init__", "self._global = False", ("self._global = None",), "None is false like False"),
    Rule(f"{_P}apply", 'size = getattr(iterable, "__len__", None)',
         ("size = None", "getattr(None,", '"XX__len__XX"', '"__LEN__"'), _FAST_OFF),
    Rule(f"{_P}apply", "None if permit else size", ("permit, None)", "(permit) or True"), _FAST_OFF),
    Rule(f"{_P}apply", "type(iterable) in _IMMUTABLE", ("type(None) in _IMMUTABLE",),
         "a tuple or range goes the `compress` way instead of slices: the same items"),
    Rule(f"{_P}apply", "if offsets is not None", ("(offsets is not None) and False",),
         "a list goes the `compress` way instead of slices: the same items and counts"),
    Rule(f"{_P}_grown", "len(items) > m", ("len(items) >= m",),
         "a list that did not grow yields nothing from its (empty) rest either way"),
    Rule(f"{_P}_apply", "(self._rng.random(m) >= knob.rate)", ("(self._rng.random(m) > knob.rate)",),
         _RANDOM_TIE),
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
    Rule("approxkit.runtime.xǁRunǁloop", "loop = self.loops.get(site_id)", ("loop = None", "get(None)"),
         "`perforate` looks the loop up first: `Run.loop` is called only for a site without one"),
    Rule("approxkit.runtime.x_perforate", "loop = run.loops.get(site_id)", ("loop = None", "get(None)"),
         "`Run.loop` finds or makes the same `LoopPerforation` (the lookup saves a call)"),
    Rule("approxkit.runtime.x_perforate", "permit: bool = False", ("permit: bool = True",), _ENDS),
    Rule("approxkit.runtime.xǁRunǁcounted", "fallbacks=c.fallbacks,", (),
         "a loop site has no fallbacks (they are counted on endorse sites): 0 either way"),
    Rule("approxkit.runtime.xǁuseǁ__init__", "isinstance(config, Config)", ("and False",),
         "Config(config) of a Config is an equal config"),
    Rule("approxkit.runtime.x_record", "run._counts.get(site_id) or", ("run._counts.get(None) or",),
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
    # approxkit/explore/store.py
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
