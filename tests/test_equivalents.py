"""Every equivalence rule of tools/equivalents.py judges code that exists: a rule whose function
is gone, or whose removed text no longer stands in that function, is dead and would hide
nothing but its own staleness (the mutation runs match rules by function and text)."""

from __future__ import annotations

import importlib
import inspect
import sys
from pathlib import Path
from typing import Any

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from equivalents import RULES, Rule, judge  # noqa: E402


def resolve(key: str) -> Any:
    """The function or method a mutmut key names (``pkg.mod.x_name``, ``pkg.mod.xǁClassǁname``),
    or None."""
    parts = key.split(".")
    for i in range(len(parts) - 1, 0, -1):
        try:
            module = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        rest = ".".join(parts[i:])
        if rest.startswith("xǁ"):
            cls, _, name = rest[2:].partition("ǁ")
            owner = getattr(module, cls, None)
            return None if owner is None else getattr(owner, name, None)
        return getattr(module, rest[2:], None) if rest.startswith("x_") else None
    return None


@pytest.mark.parametrize("rule", RULES, ids=lambda r: f"{r.function}:{r.removed[:30]}")
def test_a_rule_names_a_function_that_holds_its_removed_text(rule: Rule) -> None:
    function = resolve(rule.function)
    assert function is not None, f"{rule.function} does not exist: the rule is dead"
    assert rule.removed in inspect.getsource(inspect.unwrap(function)), (
        f"{rule.removed!r} is no longer in {rule.function}: the rule is dead")


def test_resolve_finds_functions_and_methods_and_refuses_what_is_not_there() -> None:
    assert resolve("robotics.fleets.repair.x_repair_paths") is not None
    assert resolve("approxkit.explore.explorer.xǁLedgerǁsave") is not None
    assert resolve("robotics.fleets.conflicts.x__no_such_function") is None
    assert resolve("robotics.fleets.conflicts.xǁ_NoSuchClassǁ__init__") is None


def test_judge_matches_a_rule_on_its_function_and_both_lines_only() -> None:
    rule = next(r for r in RULES if r.added)
    diff = f"--- a\n+++ b\n-    {rule.removed}\n+    {rule.added[0]}\n"
    assert judge(rule.function + "__mutmut_7", diff) == rule.reason
    assert judge(rule.function + "x__mutmut_7", diff) is None
    assert judge(rule.function + "__mutmut_7", diff.replace(rule.added[0], "something else")) is None
