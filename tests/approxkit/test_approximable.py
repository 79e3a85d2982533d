"""@ak.approximable: discovery, stable ids, blockers, methods, nested functions, endorse, param.

The functions below are decorated inside the tests that use them (``approximable(f)``), not
at import: mutation testing (tools/mutate.py) activates a mutant of the decorator per test,
after the test modules were imported, so only a decoration inside a test exercises it.
"""

import importlib.util
import os
import re
import sys
import threading
from pathlib import Path

import pytest

import approxkit as ak

M = __name__
approximable = ak.approximable


def blocked_search(xs, target):
    for i in xs:
        if i == target:
            break
    for j in ak.loop(xs, "permitted", permit=True):
        if j == target:
            return j
    for k in xs:
        for inner in xs:  # a break of an inner loop does not block the outer one
            if inner:
                break
        yield k


def weighted(xs):
    w = ak.param("weight", 1.0, levels=(1.5, 2.0))
    return [x * w for x in xs]


def sort_some(xs):
    out = []
    for x in xs:
        out.append(x)
    return ak.endorse(sorted(out), check=lambda v: len(v) == len(xs))


def make_accumulator():
    """A class whose method is decorated when the class is made (inside the test)."""

    class Accumulator:
        def __init__(self):
            self.__base = 100  # private name: must survive recompilation inside the class

        @ak.approximable
        def add(self, xs):
            total = self.__base
            for x in xs:
                total += x
            return total

    return Accumulator


def make_closure(scale):
    @ak.approximable
    def scaled(xs):
        out = []
        for x in xs:
            out.append(x * scale)
        return out

    return scaled


def test_discovered_ids_kinds_and_blockers():
    found = {s.id: s for s in ak.sites(approximable(blocked_search))}
    assert set(found) == {f"{M}.blocked_search:for_i", f"{M}.blocked_search:permitted",
                          f"{M}.blocked_search:for_k", f"{M}.blocked_search:for_inner"}
    lines = Path(__file__).read_text().splitlines()

    def line_of(site):
        return lines[int(found[f"{M}.blocked_search:{site}"].where.rsplit(":", 1)[1]) - 1]

    def blocker_lines(site):
        return [lines[int(b.rsplit(" ", 1)[1]) - 1].strip() for b in found[f"{M}.blocked_search:{site}"].blockers]

    assert blocker_lines("for_i") == ["break"]
    assert found[f"{M}.blocked_search:permitted"].blockers == ()
    assert blocker_lines("for_k") == ["yield k"]
    assert blocker_lines("for_inner") == ["break"]
    assert all(s.kind == "loop" for s in found.values())
    assert line_of("for_i").strip() == "for i in xs:"


def test_blocked_loop_cannot_be_perforated_and_says_how_to_permit():
    approximable(blocked_search)
    with pytest.raises(ak.ConfigError, match=r"break at line \d+.*permit=True"):
        with ak.use({f"{M}.blocked_search:for_i": "modulo:0.5"}):
            pass


def test_permitted_loop_is_perforated_and_counted_exactly_on_early_exit():
    site = f"{M}.blocked_search:permitted"
    search = approximable(blocked_search)
    with ak.use({site: "modulo:0.5"}) as run:
        assert list(search([1, 2, 3, 4, 5, 6], 5)) == []  # returns 5 from a generator
    assert run.stats[site].executed == 3  # 1, 3, 5: then it returned
    assert run.stats[site].skipped == 2  # 2 and 4; 6 was never reached


def test_ids_do_not_depend_on_line_numbers(tmp_path, monkeypatch):
    body = "import approxkit as ak\n\n@ak.approximable\ndef f(xs):\n    for x in xs:\n        pass\n"
    ids = []
    for i, padding in enumerate(("", "\n\n\n# moved down\n\n")):
        (tmp_path / f"moved{i}.py").write_text(padding + body)
        monkeypatch.syspath_prepend(str(tmp_path))
        ids.append([s.id.split(".", 1)[1] for s in ak.sites(f"moved{i}")])
    assert ids[0] == ids[1] == ["f:for_x"]


def test_repeated_targets_get_numbered_labels():
    @ak.approximable
    def twice(xs):
        for x in xs:
            pass
        for x in xs:
            pass

    labels = sorted(s.label for s in ak.sites(twice))
    assert labels == ["for_x", "for_x_2"]


def test_methods_keep_private_names_and_are_perforated():
    site = f"{M}.make_accumulator.<locals>.Accumulator.add:for_x"
    accumulator = make_accumulator()()
    assert accumulator.add([1, 2, 3, 4]) == 110
    with ak.use({site: "modulo:0.5"}):
        assert accumulator.add([1, 2, 3, 4]) == 104


def test_nested_functions_keep_their_closure():
    scaled = make_closure(3)
    site = f"{M}.make_closure.<locals>.scaled:for_x"
    assert scaled([1, 2]) == [3, 6]
    with ak.use({site: "truncate:0.5"}):
        assert scaled([1, 2, 3, 4]) == [3, 6]
    assert make_closure(10)([1]) == [10]


@ak.approximable
def tree_sum(tree: list) -> int:
    """A recursive approximable function (its own name is the decorated function)."""
    total = 0
    for node in tree:
        total += tree_sum(node) if isinstance(node, list) else node
    return total


def test_a_recursive_function_calls_itself_decorated():
    tree = [[2, 3, [4, 5]], 1, 6, [7, 8], 9]
    site = f"{M}.tree_sum:for_node"
    assert tree_sum(tree) == 45
    with ak.use({site: "modulo:0.5"}) as run:
        assert tree_sum(tree) == (2 + 4) + 6 + 9  # each level keeps its items 0, 2, ...
    assert run.stats[site].entries == 3  # the recursive calls were perforated too
    with ak.use({site: "exact"}) as run:
        assert tree_sum(tree) == 45
    assert run.stats[site].entries == 4


def test_param_takes_its_value_only_under_a_value_knob():
    site = f"{M}.weighted:weight"
    weighted_ = approximable(weighted)
    assert weighted_([1, 2]) == [1.0, 2.0]
    (found,) = ak.sites(weighted_)
    assert found.kind == "param" and [str(k) for k in found.levels] == ["value:1.5", "value:2"]
    with ak.use({site: "value:2"}):
        assert weighted_([1, 2]) == [2, 4]
    with pytest.raises(ak.ConfigError, match="param sites take: exact, value"):
        with ak.use({site: "modulo:0.5"}):
            pass


def test_endorse_falls_back_to_an_exact_rerun_and_counts_it():
    loop_site, endorse_site = f"{M}.sort_some:for_x", f"{M}.sort_some:endorse"
    sort = approximable(sort_some)
    with ak.use({loop_site: "modulo:0.5"}) as run:
        assert sort([3, 1, 2, 0]) == [0, 1, 2, 3]
    assert run.stats[endorse_site].fallbacks == 1
    with ak.use({loop_site: "exact"}) as run:
        assert sort([3, 1, 2]) == [1, 2, 3]
    assert run.stats[endorse_site].fallbacks == 0


def keep_all(xs):
    out = []
    for x in xs:
        out.append(x)
    return ak.endorse(out, check=lambda v: v[len(xs) - 1] is not None)  # IndexError when short


def test_an_endorse_check_that_raises_rejects_the_value_and_reruns_exactly():
    loop_site, endorse_site = f"{M}.keep_all:for_x", f"{M}.keep_all:endorse"
    keep = approximable(keep_all)
    with ak.use({loop_site: "modulo:0.5"}) as run:
        assert keep([5, 6, 7, 8]) == [5, 6, 7, 8]
    assert run.stats[endorse_site].fallbacks == 1 and run.stats[loop_site].skipped == 2


def test_an_endorse_check_that_raises_at_run_time_rejects_too():
    namespace: dict = {"ak": ak, "__name__": "repl"}
    exec("def g(xs):\n    return ak.endorse([x for x in ak.loop(xs, 'items')],"
         " check=lambda v: v[len(xs) - 1])\n", namespace)
    g = ak.approximable(discover=False)(namespace["g"])
    ak.declare("repl.g:items", "loop")
    with ak.use({"repl.g:items": "modulo:0.5"}) as run:
        assert g([1, 2, 3, 4]) == [1, 2, 3, 4]
    assert run.stats["repl.g:endorse"].fallbacks == 1


def test_endorse_costs_nothing_and_checks_nothing_when_exact():
    calls = []
    approximable(sort_some)  # known, so that a config can name its loop

    @ak.approximable
    def f(x):
        return ak.endorse(x, check=lambda v: calls.append(v) or True)

    assert f(3) == 3 and calls == []
    with ak.use({}), ak.use({f"{M}.sort_some:for_x": "exact"}):  # all exact: nothing to check
        f(4)
    assert calls == []
    with ak.use({f"{M}.sort_some:for_x": "modulo:0.5"}):  # approximate somewhere: checked
        f(5)
    assert calls == [5]


def test_lambdas_and_sourceless_functions_say_so_and_point_to_ak_loop():
    with pytest.raises(ak.SourceError, match=r"lambda.*ak\.loop"):
        ak.approximable(lambda xs: xs)
    namespace: dict = {"ak": ak}
    exec("def typed_at_repl(xs):\n    return [x for x in ak.loop(xs, 'l')]\n", namespace)
    with pytest.raises(ak.SourceError, match=r"cannot be read.*discover=False.*ak\.loop"):
        ak.approximable(namespace["typed_at_repl"])


def test_discover_false_uses_explicit_sites_at_run_time():
    namespace: dict = {"ak": ak, "__name__": "repl"}
    exec("def f(xs):\n    return [x for x in ak.loop(xs, 'items')]\n", namespace)
    f = ak.approximable(discover=False)(namespace["f"])
    ak.declare("repl.f:items", "loop")
    with ak.use({"repl.f:items": "modulo:0.5"}) as run:
        assert f([1, 2, 3, 4]) == [1, 3]
    assert run.stats["repl.f:items"].skipped == 2


def test_configs_never_leak_across_threads():
    site = f"{M}.sort_some:for_x"
    sort = approximable(sort_some)
    results: dict[str, list] = {}
    barrier = threading.Barrier(2)

    def approximate():
        with ak.use({site: "modulo:0.75"}) as run:
            barrier.wait()
            results["approx"] = [sort(list(range(8))) for _ in range(50)]
            results["fallbacks"] = [run.stats[f"{M}.sort_some:endorse"].fallbacks]
            barrier.wait()

    def exact():
        barrier.wait()
        results["exact"] = [ak.active(site) for _ in range(50)]
        barrier.wait()

    threads = [threading.Thread(target=approximate), threading.Thread(target=exact)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(k == ak.Exact() for k in results["exact"])
    assert results["approx"] == [list(range(8))] * 50  # each call fell back to the exact sort
    assert results["fallbacks"] == [50]


def test_exact_block_overrides_an_outer_config():
    site = f"{M}.collect_all:for_x"
    collect = approximable(collect_all)
    with ak.use({site: "modulo:0.5"}):
        assert collect([1, 2, 3, 4]) == [1, 3]
        with ak.exact():
            assert collect([1, 2, 3, 4]) == [1, 2, 3, 4]
            assert ak.active(site) == ak.Exact()


def collect_all(xs):
    out = []
    for x in xs:
        out.append(x)
    return out


def test_native_sites_are_configured_listed_and_counted():
    site = f"{M}.kernel:steps"
    ak.declare(site, "loop", ["modulo:0.5"])
    assert ak.active(site) == ak.Exact()
    with ak.use({site: "modulo:0.5"}) as run:
        assert ak.active(site) == ak.Modulo(0.5)
        ak.record(site, executed=5, skipped=5)
    assert (run.stats[site].executed, run.stats[site].skipped) == (5, 5)
    listed = {s.id: s for s in ak.sites(M)}
    assert listed[site].kind == "loop" and listed[site].levels == (ak.Modulo(0.5),)


@pytest.fixture
def fresh_module(tmp_path, monkeypatch):
    """``load(name, source)``: the source as a new module named ``<name>_<process id>``, so that
    neither the site registry nor the decorator's caches know it, also in a process forked from
    one that ran the suite before (as mutation testing runs each mutant's tests)."""

    def load(name, source):
        name = f"{name}_{os.getpid()}"
        path = tmp_path / f"{name}.py"
        path.write_text(source)
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        monkeypatch.setitem(sys.modules, name, module)
        spec.loader.exec_module(module)
        return module

    return load


EXPLICIT = Path(__file__).with_name("explicit_sites_module.py")


def test_discover_false_sites_are_known_at_decoration_listed_and_configurable(fresh_module):
    mod = fresh_module("explicit", EXPLICIT.read_text())
    prefix = f"{mod.__name__}.explicit"
    listed = {s.id: s for s in ak.sites(mod.explicit)}
    assert {i: s.kind for i, s in listed.items()} == {
        f"{prefix}:items": "loop", f"{prefix}:scale": "param", f"{prefix}:endorse": "endorse"}
    # the endorse site a run-time ak.endorse may use is placed at the function
    file, line = listed[f"{prefix}:endorse"].where.rsplit(":", 1)
    assert file.endswith(f"{mod.__name__}.py")
    assert EXPLICIT.read_text().splitlines()[int(line) - 1].startswith(("@ak.approximable", "def explicit"))
    # configurable before the first call
    with ak.use({f"{prefix}:items": "modulo:0.5", f"{prefix}:scale": "value:10"}) as run:
        assert mod.explicit([1, 2, 3, 4]) == (1 + 3) * 10
    assert run.stats[f"{prefix}:items"].skipped == 2
    with ak.use({f"{prefix}:items": "modulo:0.5"}):  # a param no knob names keeps its default
        assert mod.explicit([1, 2, 3, 4]) == 1 + 3
    assert mod.explicit([1, 2, 3, 4]) == 10


RUN_TIME_FORMS = """
import approxkit as ak


@ak.approximable(discover=False)
def checked(xs):
    return ak.endorse(sum(ak.loop(xs, "items")), check=lambda t: t % 2 == 0)


@ak.approximable(discover=False)
def until(xs, stop):
    ran = []
    for x in ak.loop(xs, "items", permit=True):
        ran.append(x)
        if x == stop:
            break
    return ran


@ak.approximable(discover=False, namespace="pkg.moved_away")
def moved(xs):
    return sum(ak.loop(xs, "items"))


def plain(xs):
    total = 0
    for x in xs:
        total += x
    return total
"""


def test_run_time_forms_of_a_discover_false_function(fresh_module):
    mod = fresh_module("forms", RUN_TIME_FORMS)
    checked, until = f"{mod.__name__}.checked", f"{mod.__name__}.until"
    assert sorted(s.id for s in ak.sites(mod.checked)) == [f"{checked}:endorse", f"{checked}:items"]
    with ak.use({f"{checked}:items": "exact"}) as run:
        assert mod.checked([1, 2, 3, 4]) == 10  # the check is skipped when all is exact
    with ak.use({f"{checked}:items": "modulo:0.5"}) as run:
        assert mod.checked([1, 2, 3, 5]) == 4  # 1 + 3 passes the check
        assert mod.checked([1, 2, 4, 4]) == 11  # 1 + 4 fails: re-run exactly
    assert run.stats[f"{checked}:endorse"].fallbacks == 1
    with ak.use({f"{until}:items": "modulo:0.5"}) as run:
        assert mod.until(list(range(10)), 6) == [0, 2, 4, 6]
    counted = run.stats[f"{until}:items"]  # permit=True: counted up to the break
    assert (counted.executed, counted.skipped) == (4, 3)


def test_namespaced_sites_of_fresh_functions_use_the_namespace(fresh_module):
    mod = fresh_module("namespaced", RUN_TIME_FORMS)
    with ak.use({"pkg.moved_away.moved:items": "modulo:0.5"}) as run:
        assert mod.moved([1, 2, 3, 4]) == 4
    assert run.stats["pkg.moved_away.moved:items"].skipped == 2
    direct = ak.approximable(mod.plain, namespace="pkg.direct")  # the one-call form
    assert [s.id for s in ak.sites(direct)] == ["pkg.direct.plain:for_x"]
    with ak.use({"pkg.direct.plain:for_x": "modulo:0.5"}):
        assert direct([1, 2, 3, 4]) == 4


SAME_SOURCE = "import approxkit as ak\n\n\ndef f(xs):\n    return sum(ak.loop(xs, 'items'))\n"


def test_the_same_source_in_two_modules_keeps_each_ones_namespace(fresh_module):
    """Equal code objects (one source, two modules) compare equal: each function keeps the
    namespace it was decorated with."""
    a, b = fresh_module("same_a", SAME_SOURCE), fresh_module("same_b", SAME_SOURCE)
    fa = ak.approximable(discover=False, namespace="pkg.elsewhere")(a.f)
    fb = ak.approximable(discover=False)(b.f)
    ak.declare("pkg.elsewhere.f:items", "loop")
    ak.declare(f"{b.__name__}.f:items", "loop")
    with ak.use({f"{b.__name__}.f:items": "modulo:0.5"}) as run:
        assert fa([1, 2, 3, 4]) == 10 and fb([1, 2, 3, 4]) == 4
    assert run.stats[f"{b.__name__}.f:items"].skipped == 2
    with ak.use({"pkg.elsewhere.f:items": "modulo:0.5"}) as run:
        assert fa([1, 2, 3, 4]) == 4 and fb([1, 2, 3, 4]) == 10
    assert run.stats["pkg.elsewhere.f:items"].skipped == 2


TWICE = """
import approxkit as ak

SCALE = 1


@ak.approximable(namespace="pkg.tool")
def scaled(xs):
    total = 0
    for x in xs:
        total += x
    return ak.endorse(total * SCALE)
"""


def test_one_file_loaded_under_two_names_runs_with_each_ones_globals(fresh_module):
    """As ``python -m pkg.tool`` does (``__main__`` and ``pkg.tool``): one namespace, equal
    code, two modules, each with its own globals."""
    first, second = fresh_module("tool_main", TWICE), fresh_module("tool", TWICE)
    second.SCALE = 10
    assert (first.scaled([1, 2]), second.scaled([1, 2])) == (3, 30)
    with ak.use({"pkg.tool.scaled:for_x": "modulo:0.5"}):
        assert (first.scaled([1, 2]), second.scaled([1, 2])) == (1, 10)


def test_run_time_sites_of_code_without_a_module_name_are_under_main():
    namespace: dict = {"ak": ak}  # exec'd without __name__
    exec("def typed(xs):\n    return [x for x in ak.loop(xs, 'items')]\n", namespace)
    ak.declare("__main__.typed:items", "loop")
    with ak.use({"__main__.typed:items": "modulo:0.5"}) as run:
        assert namespace["typed"]([1, 2, 3, 4]) == [1, 3]
    assert run.stats["__main__.typed:items"].skipped == 2


def test_an_endorse_check_failing_outside_any_approximable_call_says_so():
    def outside(x):
        return ak.endorse(x, check=lambda v: v > 10)

    site = f"{M}.test_an_endorse_check_failing_outside_any_approximable_call_says_so.<locals>.outside:endorse"
    assert outside(3) == 3  # no config: nothing is checked
    approximate = ak.declare(f"{M}.elsewhere:steps", "loop").id
    with ak.use({approximate: "modulo:0.5"}):
        with pytest.raises(ak.EndorseFailure) as failure:
            outside(3)
        assert outside(11) == 11
    assert str(failure.value) == (f"endorse check at {site!r} failed under approximation and no "
                                  "@ak.approximable call encloses it to re-run exactly")
    assert failure.value.site_id == site


def test_only_plain_functions_can_be_decorated():
    with pytest.raises(ak.ApproxkitError, match="^@ak.approximable needs a plain function, got "
                                                "<built-in function len>$"):
        ak.approximable(len)


def test_approxkit_sites_lists_discover_false_sites(tmp_path):
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "approxkit", "sites", "tests.approxkit.explicit_sites_module", "--json"],
        capture_output=True, text=True, check=True, cwd=Path(__file__).parents[2],
    ).stdout
    assert "tests.approxkit.explicit_sites_module.explicit:items" in out


def test_async_def_endorse_failure_reruns_exactly():
    import asyncio

    @ak.approximable
    async def total(xs):
        s = 0
        for x in xs:
            s += x
            await asyncio.sleep(0)
        return ak.endorse(s, check=lambda v: v == sum(xs))

    assert asyncio.run(total([1, 2, 3])) == 6
    site = f"{M}.test_async_def_endorse_failure_reruns_exactly.<locals>.total"
    with ak.use({f"{site}:for_x": "modulo:0.5"}) as run:
        assert asyncio.run(total([1, 2, 3, 4])) == 10  # the approximate 1 + 3 failed its check
    assert run.stats[f"{site}:endorse"].fallbacks == 1
    assert run.stats[f"{site}:for_x"].skipped == 2


def test_generators_that_endorse_are_refused_at_decoration():
    def gen(xs):
        for x in xs:
            yield ak.endorse(x, check=bool)

    async def agen(xs):
        for x in xs:
            yield ak.endorse(x, check=bool)

    for fn, kind in ((gen, "a generator"), (agen, "an async generator")):
        with pytest.raises(ak.ApproxkitError, match=f"cannot re-run {kind} exactly.*endorse.*"
                                                    r"\(allowed: ak.endorse in plain and async def functions\)$"):
            ak.approximable(fn)


def test_an_all_exact_config_counts_loops_but_skips_checks():
    checked = []

    @ak.approximable
    def f(xs):
        out = [x for x in ak.loop(xs, "items")]
        return ak.endorse(out, check=lambda v: checked.append(v) or True)

    site = f"{M}.test_an_all_exact_config_counts_loops_but_skips_checks.<locals>.f"
    with ak.use({f"{site}:items": "exact"}) as run:
        assert f([1, 2, 3]) == [1, 2, 3]
    assert run.stats[f"{site}:items"].executed == 3 and checked == []


def loop_param_endorse(checked):
    """A function with a loop, a param and an endorse whose check notes what it saw, and a
    memo site it calls."""

    @ak.memoize(site="tests.observed:memo")
    def square(x):
        return x * x

    def f(xs):
        w = ak.param("w", 2, levels=(3,))
        out = [square(x) * w for x in ak.loop(xs, "items")]
        return ak.endorse(out, check=lambda v: checked.append(v) or True)

    return approximable(f)


def test_a_plain_all_exact_run_calls_its_functions_directly_and_still_counts(monkeypatch):
    """The all-exact fast path: no `Run.call` in between, params are their defaults, no check
    runs, and every loop entry and iteration is counted as before."""
    checked = []
    f = loop_param_endorse(checked)
    site = f.__approxkit_function__
    monkeypatch.setattr(ak.Run, "call", lambda *a, **k: pytest.fail("Run.call on a plain run"))
    with ak.use({f"{site}:items": "exact", f"{site}:w": "exact"}) as run:
        assert not run.observed
        assert f([1, 2, 3]) == [2, 8, 18]
        assert f(xs=[4]) == [32]
    counted = run.stats[f"{site}:items"]
    assert (counted.executed, counted.skipped, counted.entries) == (4, 0, 2)
    assert checked == []


class Watching(ak.Run):
    """A run that watches its sites, like hotspots' instrumented run: calls and look-ups noted."""

    __slots__ = ("seen",)

    def __init__(self, config):
        super().__init__(config)
        self.seen = []
        knobs, seen = dict(self.knobs), self.seen

        class Looked(dict):
            def get(self, site_id, default=None):
                seen.append(("look", site_id))
                return knobs.get(site_id, default)

        self.knobs = Looked(knobs)

    def call(self, site_id, fn, /, *args, **kwargs):
        self.seen.append(("call", site_id))
        return fn(*args, **kwargs)


def test_an_observed_run_sees_every_call_and_param_look_up():
    """A `Run` subclass (hotspots) under an all-exact config sees the function's call and
    its memo's through `Run.call`, and its param's look-up; loops still count, no check runs."""
    from approxkit.runtime import CURRENT

    checked = []
    f = loop_param_endorse(checked)
    site = f.__approxkit_function__
    run = Watching(ak.Config({f"{site}:items": "exact"}))
    assert run.observed
    token = CURRENT.set(run)
    try:
        assert f([1, 2]) == [2, 8]
    finally:
        CURRENT.reset(token)
    assert ("call", site) in run.seen and ("look", f"{site}:w") in run.seen
    assert ("call", "tests.observed:memo") in run.seen
    assert run.stats[f"{site}:items"].executed == 2 and checked == []
    assert not Watching(ak.Config({f"{site}:items": "modulo:0.5"})).observed  # approximates


def signatures(log):
    """Functions of every parameter kind, each returning what it was given; ``log`` records the
    default objects they saw (a mutable default is passed on, not copied)."""

    def plain(a, b=2):
        for _ in (a,):
            pass
        return a, b

    def positional_only(a, b=[], /, c=3):  # noqa: B006 - the default's identity is what is tested
        for _ in (a,):
            log.append(b)
        return a, len(b), c

    def keyword_only(a, *, k, w=5):
        for _ in (a,):
            pass
        return a, k, w

    def variadic(*args, **kwargs):
        for _ in args:
            pass
        return args, kwargs

    def everything(a, /, b, *rest, k=1, **extra):
        for _ in rest:
            pass
        return a, b, rest, k, extra

    def shadowing(_ak_run, _ak_get=1, *, _ak__exact=2):  # the wrapper's own names are taken
        for _ in (_ak_run,):
            pass
        return _ak_run, _ak_get, _ak__exact

    return {"plain": (plain, [((1,), {}), ((1, 7), {}), ((), {"a": 1, "b": 4})]),
            "positional_only": (positional_only, [((1,), {}), ((1, [9]), {"c": 0})]),
            "keyword_only": (keyword_only, [((1,), {"k": 2}), ((), {"a": 1, "k": 2, "w": 0})]),
            "variadic": (variadic, [((), {}), ((1, 2), {"x": 3})]),
            "everything": (everything, [((1, 2), {}), ((1, 2, 3, 4), {"k": 5, "z": 6}),
                                        ((1,), {"b": 2})]),
            "shadowing": (shadowing, [((1,), {}), ((1, 2), {"_ak__exact": 3})])}


@pytest.mark.parametrize("name", ["plain", "positional_only", "keyword_only", "variadic",
                                  "everything", "shadowing"])
def test_a_decorated_function_takes_its_arguments_like_the_function_itself(name):
    """The wrapper is made with the function's own parameters: the same signature, results,
    defaults (the same objects) and argument errors, with no config, an all-exact config and
    an approximate one."""
    import inspect

    log, decorated_log = [], []
    fn, calls = signatures(log)[name]
    original = signatures(decorated_log)[name][0]
    decorated = approximable(original)
    assert inspect.signature(decorated) == inspect.signature(fn)
    assert decorated.__name__ == name and decorated.__wrapped__ is original
    loop = next(s.id for s in ak.sites(decorated) if s.kind == "loop")
    for config in ({}, {loop: "exact"}, {loop: "modulo:0.5"}):
        with ak.use(config):
            for args, kwargs in calls:
                assert decorated(*args, **kwargs) == fn(*args, **kwargs)
            for args, kwargs in (((), {}), ((1, 2, 3, 4, 5), {"nope": 1}), ((1,), {"a": 1})):
                try:
                    expected = fn(*args, **kwargs)
                except TypeError as error:
                    with pytest.raises(TypeError, match=f"^{re.escape(str(error))}$"):
                        decorated(*args, **kwargs)
                else:
                    assert decorated(*args, **kwargs) == expected
    if name == "positional_only":  # the calls without b saw the default list itself
        defaults = [b for b in decorated_log if not b]
        assert len(defaults) == 3 and all(b is original.__defaults__[0] for b in defaults)


def test_a_for_statement_inside_an_exact_block_of_an_approximated_function_runs_everything():
    @ak.approximable
    def f(xs):
        out = []
        with ak.exact():
            for x in xs:
                out.append(x)
        for y in xs:
            out.append(-y)
        return out

    site = f"{M}.test_a_for_statement_inside_an_exact_block_of_an_approximated_function_runs_everything.<locals>.f"
    with ak.use({f"{site}:for_x": "modulo:0.5", f"{site}:for_y": "modulo:0.5"}) as run:
        assert f([1, 2, 3, 4]) == [1, 2, 3, 4, -1, -3]
    assert run.stats[f"{site}:for_x"].executed == 0 and run.stats[f"{site}:for_y"].executed == 2


def test_perforated_for_statements_keep_continue_else_and_nesting():
    """A perforated for statement is compiled into a loop of its own (approxkit.discovery):
    continue, its else clause (which may continue an outer loop), nested perforated loops and
    an explicit ak.loop keep their meaning."""

    def f(rows):
        out = []
        for row in rows:
            for x in ak.loop(row, "cells"):
                if x < 0:
                    continue
                for y in range(x):
                    out.append((x, y))
            else:
                out.append("end")
                if not row:
                    continue
            out.append(len(row))
        else:
            out.append("done")
        return out

    decorated = approximable(f)
    site = f"{M}.test_perforated_for_statements_keep_continue_else_and_nesting.<locals>.f"
    rows = [[2, -1, 3], [], [1]]
    assert decorated(rows) == f(rows)
    with ak.use({f"{site}:{label}": "exact" for label in ("for_row", "cells", "for_y")}) as run:
        assert decorated(rows) == f(rows)
    assert run.stats[f"{site}:for_y"].executed == 2 + 3 + 1
    with ak.use({f"{site}:cells": "modulo:0.5", f"{site}:for_y": "modulo:0.5"}) as run:
        assert decorated(rows) == [(2, 0), (3, 0), (3, 2), "end", 3, "end", (1, 0), "end", 1, "done"]
    assert (run.stats[f"{site}:cells"].executed, run.stats[f"{site}:cells"].skipped) == (3, 1)
