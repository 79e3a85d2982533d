"""Reading a decorated function's source: its sites, and compiled versions of it.

The *exact* version has every ``ak.loop(x, ...)`` replaced by ``x``, ``ak.param(name, d)`` by
``d`` and ``ak.endorse(v, ...)`` by ``v``, so with no config active it runs the user's own code
at full speed. The *approximate* version routes each site through the runtime (helpers passed in
as closure cells, so the module's globals are not touched); the versions run under an
all-exact config route only some of them (see `Discovered`). All keep the original file and
line numbers for tracebacks.
"""

from __future__ import annotations

import ast
import copy as copy_module
import linecache
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from types import CellType, CodeType, FunctionType, ModuleType
from typing import Any

from approxkit.errors import SourceError
from approxkit.knobs import ENDORSE, LOOP, PARAM, Knob, Value
from approxkit.sites import DEFAULT_LEVELS, Site, site_id_for, where_of

API_NAMES = ("loop", "param", "endorse")
# single leading underscore: these names must survive private-name mangling inside classes
HELPERS = {"loop": "_ak_perforate_", "param": "_ak_param_", "endorse": "_ak_endorse_",
           "get": "_ak_get_", "no_run": "_ak_no_run_", "len": "_ak_len_"}
_SCOPES = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)
_NO_SOURCE_HINT = (
    "so its for-loops cannot be discovered; define it in a file, or decorate with "
    "@ak.approximable(discover=False), mark loops explicitly with ak.loop(iterable, 'label') "
    "and declare each with ak.declare('<module>.<function>:label', 'loop')"
)


@dataclass(frozen=True)
class _SiteNode:
    site: Site
    permit: bool
    perforate: bool


class _Analysis:
    """Maps the AST nodes of one function to the sites they are."""

    def __init__(self, node: ast.FunctionDef | ast.AsyncFunctionDef, fn: FunctionType,
                 api: Mapping[str, Callable[..., Any]], namespace: str,
                 plain_loops: bool = True) -> None:
        self._fn = fn
        self._plain_loops = plain_loops
        self._api = api
        self._filename = fn.__code__.co_filename
        self._prefix = (namespace, fn.__qualname__)
        self.by_node: dict[int, _SiteNode] = {}
        self.sites: dict[str, Site] = {}
        self._auto: dict[str, int] = {}
        for child in _walk_scope(node.body):
            if isinstance(child, ast.For):
                self._for(child)
            elif isinstance(child, ast.Call) and id(child) not in self.by_node:
                self._call(child)

    def api_name(self, node: ast.AST) -> str | None:
        """'loop' / 'param' / 'endorse' when ``node`` calls that approxkit function."""
        if not isinstance(node, ast.Call):
            return None
        func, env = node.func, self._fn.__globals__
        if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name):
            module = env.get(func.value.id)
            if (isinstance(module, ModuleType) and func.attr in API_NAMES
                    and getattr(module, func.attr, None) is self._api[func.attr]):
                return func.attr
        elif isinstance(func, ast.Name):
            obj = env.get(func.id)
            for name in API_NAMES:
                if obj is self._api[name]:
                    return name
        return None

    def _bounds(self, node: ast.expr, label: str, lineno: int) -> tuple[float | None, float | None]:
        try:
            lo, hi = ast.literal_eval(node)
            if not all(v is None or isinstance(v, int | float) for v in (lo, hi)):
                raise ValueError
        except (ValueError, TypeError, SyntaxError):
            raise SourceError(
                f"ak.param({label!r}, bounds=...) must be a literal (low, high) pair of numbers "
                f"or None ({where_of(self._filename, lineno)})"
            ) from None
        return lo, hi

    def _add(self, node: ast.AST, label: str, kind: str, *, levels: tuple[Knob, ...] = (),
             blockers: tuple[str, ...] = (), permit: bool = False,
             bounds: tuple[float | None, float | None] = (None, None)) -> None:
        site_id = site_id_for(*self._prefix, label)
        where = where_of(self._filename, getattr(node, "lineno", 0))
        if site_id in self.sites and kind != ENDORSE:
            raise SourceError(f"site label {label!r} is used twice in {self._fn.__qualname__} ({where})")
        site = Site(site_id, kind, where, levels or DEFAULT_LEVELS[kind], blockers, bounds)
        self.sites.setdefault(site_id, site)
        self.by_node[id(node)] = _SiteNode(site, permit, perforate=kind == LOOP and not blockers)

    def _for(self, node: ast.For) -> None:
        call = node.iter
        if self.api_name(call) == "loop":
            assert isinstance(call, ast.Call)
            label, permit = self._loop_args(call)
            blockers = () if permit else _blockers(node)
            self._add(call, label, LOOP, blockers=blockers, permit=permit)
            return
        if not self._plain_loops:
            return
        base = "for_" + _target_name(node.target)
        count = self._auto[base] = self._auto.get(base, 0) + 1
        label = base if count == 1 else f"{base}_{count}"
        self._add(node, label, LOOP, blockers=_blockers(node))

    def _call(self, node: ast.Call) -> None:
        name = self.api_name(node)
        if name == "loop":
            label, permit = self._loop_args(node)
            self._add(node, label, LOOP, permit=permit)
        elif name == "param":
            label = self._literal_label(node, "param")
            levels: tuple[Knob, ...] = ()
            bounds: tuple[float | None, float | None] = (None, None)
            for kw in node.keywords:
                if kw.arg == "bounds":
                    bounds = self._bounds(kw.value, label, node.lineno)
                if kw.arg == "levels":
                    try:
                        levels = tuple(Value(x) for x in ast.literal_eval(kw.value))
                    except ValueError:
                        raise SourceError(
                            f"ak.param({label!r}, levels=...) must be a literal tuple of numbers "
                            f"({where_of(self._filename, node.lineno)})"
                        ) from None
            self._add(node, label, PARAM, levels=levels, bounds=bounds)
        elif name == "endorse":
            self._add(node, "endorse", ENDORSE)

    def _literal_label(self, call: ast.Call, what: str) -> str:
        index = 1 if what == "loop" else 0
        arg = call.args[index] if len(call.args) > index else next(
            (kw.value for kw in call.keywords if kw.arg in ("label", "name")), None)
        if not (isinstance(arg, ast.Constant) and isinstance(arg.value, str)):
            raise SourceError(
                f"ak.{what}(...) needs its label as a string literal "
                f"({where_of(self._filename, call.lineno)})"
            )
        return arg.value

    def _loop_args(self, call: ast.Call) -> tuple[str, bool]:
        label = self._literal_label(call, "loop")
        permit = any(
            kw.arg == "permit" and isinstance(kw.value, ast.Constant) and kw.value.value is True
            for kw in call.keywords
        )
        return label, permit


def _walk_scope(nodes: list[ast.stmt]) -> Iterator[ast.AST]:
    """The nodes of one function body in source order, not entering nested scopes."""
    stack: list[ast.AST] = list(reversed(nodes))
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, _SCOPES):
            continue
        stack.extend(reversed(list(ast.iter_child_nodes(node))))


def _blockers(loop: ast.For) -> tuple[str, ...]:
    """How the loop's body can leave early: break (of this loop), return, raise, yield."""
    found: list[str] = []

    def visit(node: ast.AST, in_inner_loop: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, _SCOPES):
                continue
            if isinstance(child, ast.Break) and not in_inner_loop:
                found.append(f"break at line {child.lineno}")
            elif isinstance(child, ast.Return | ast.Raise):
                found.append(f"{type(child).__name__.lower()} at line {child.lineno}")
            elif isinstance(child, ast.Yield | ast.YieldFrom):
                found.append(f"yield at line {child.lineno}")
            visit(child, in_inner_loop or isinstance(child, ast.For | ast.While | ast.AsyncFor))

    for stmt in loop.body:
        visit(ast.Module(body=[stmt], type_ignores=[]), False)
    return tuple(found)


def _target_name(target: ast.expr) -> str:
    if isinstance(target, ast.Name):
        return target.id
    if isinstance(target, ast.Tuple | ast.List):
        return "_".join(_target_name(e) for e in target.elts)
    if isinstance(target, ast.Starred):
        return _target_name(target.value)
    return "".join(ch if ch.isalnum() else "_" for ch in ast.unparse(target)).strip("_")


EXACT: frozenset[str] = frozenset()
COUNTING = frozenset({"loop"})
OBSERVED = frozenset({"loop", "param"})
APPROXIMATE = frozenset(API_NAMES)


class _Rewriter(ast.NodeTransformer):
    """Builds one version: the site calls named in ``routes`` go through the runtime, the
    others are stripped (`EXACT` strips all, `COUNTING` all but loops, `OBSERVED` all but
    loops and params, `APPROXIMATE` none)."""

    def __init__(self, analysis: _Analysis, routes: frozenset[str]) -> None:
        self.analysis = analysis
        self.routes = routes
        self._loops = 0  # perforated for statements so far: their variables' suffix

    def visit_FunctionDef(self, node: ast.FunctionDef) -> ast.AST:
        return node  # nested scopes are left alone (they may be decorated themselves)

    visit_AsyncFunctionDef = visit_FunctionDef  # type: ignore[assignment]
    visit_Lambda = visit_FunctionDef  # type: ignore[assignment]
    visit_ClassDef = visit_FunctionDef  # type: ignore[assignment]

    def visit_For(self, node: ast.For) -> ast.AST | list[ast.stmt]:
        info = self.analysis.by_node.get(id(node))
        explicit = self.analysis.by_node.get(id(node.iter))  # for x in ak.loop(xs, "label")
        self.generic_visit(node)
        if "loop" not in self.routes:
            return node
        if info is not None and info.perforate:
            return self._entered(node, node.iter, info.site.id)
        if explicit is not None and explicit.perforate and not explicit.permit:
            assert isinstance(node.iter, ast.Call)  # the helper call `visit_Call` made of it
            return self._entered(node, node.iter.args[0], explicit.site.id)
        return node

    def _entered(self, node: ast.For, iterable: ast.expr, site_id: str) -> list[ast.stmt]:
        """The for statement taking its iterations from the runtime's ``enter`` and, for a list
        that grows while they run, from its loop's ``more`` (see `approxkit.perforation`). Its
        body has no break (a blocker), so its else clause always runs: after the loop."""
        self._loops += 1
        source, kept, m, loop = (f"_ak_{name}{self._loops}_" for name in ("source", "kept", "m", "loop"))

        def load(name: str) -> ast.Name:
            return ast.Name(name, ast.Load())

        def store(*names: str) -> ast.expr:
            targets: list[ast.expr] = [ast.Name(name, ast.Store()) for name in names]
            return targets[0] if len(targets) == 1 else ast.Tuple(targets, ast.Store())

        grown = ast.BoolOp(ast.Or(), [
            ast.Compare(load(m), [ast.Lt()], [ast.Constant(0)]),
            ast.Compare(ast.Call(load(HELPERS["len"]), [load(source)], []), [ast.LtE()], [load(m)]),
        ])
        more = ast.Call(ast.Attribute(load(loop), "more", ast.Load()), [load(source), load(m)], [])
        statements: list[ast.stmt] = [
            ast.Assign([store(source)], iterable),
            ast.Assign([store(kept, m, loop)], _entry(site_id, load(source))),
            ast.While(ast.Constant(True), [
                ast.For(node.target, load(kept), node.body, [], None),
                ast.If(grown, [ast.Break()], []),
                ast.Assign([store(kept, m)], more),
            ], []),
        ]
        for statement in statements:
            ast.copy_location(statement, node)
        return [*statements, *node.orelse]

    def visit_Call(self, node: ast.Call) -> ast.AST:
        info = self.analysis.by_node.get(id(node))
        name = self.analysis.api_name(node)
        self.generic_visit(node)
        if info is None or name is None:
            return node
        first = node.args[0] if node.args else _keyword(node, "iterable" if name == "loop" else "value")
        if name == "param":
            default = node.args[1] if len(node.args) > 1 else _keyword(node, "default")
            if name not in self.routes:
                return default
            return _helper_call("param", info.site.id, default)
        if name not in self.routes or (name == "loop" and not info.perforate):
            return first
        if name == "loop":
            return _helper_call("loop", info.site.id, first, ast.Constant(info.permit))
        check = node.args[1] if len(node.args) > 1 else _keyword(node, "check", ast.Constant(None))
        return _helper_call("endorse", info.site.id, first, check)


def _entry(site_id: str, source: ast.expr) -> ast.expr:
    """``(_ak_get_() or _ak_no_run_).loops[site_id].enter(source)``: the run's loop state for
    the site (see `approxkit.runtime.Loops`), entered with one call."""
    run = ast.BoolOp(ast.Or(), [ast.Call(ast.Name(HELPERS["get"], ast.Load()), [], []),
                                ast.Name(HELPERS["no_run"], ast.Load())])
    state = ast.Subscript(ast.Attribute(run, "loops", ast.Load()), ast.Constant(site_id), ast.Load())
    return ast.Call(ast.Attribute(state, "enter", ast.Load()), [source], [])


def _keyword(call: ast.Call, name: str, default: ast.expr | None = None) -> ast.expr:
    for kw in call.keywords:
        if kw.arg == name:
            return kw.value
    if default is None:
        raise SourceError(f"call at line {call.lineno} is missing its {name!r} argument")
    return default


def _helper_call(name: str, site_id: str, *args: ast.expr) -> ast.Call:
    if name == "loop":
        call_args = [args[0], ast.Constant(site_id), *args[1:]]
    else:
        call_args = [ast.Constant(site_id), *args]
    return ast.Call(func=ast.Name(HELPERS[name], ast.Load()), args=call_args, keywords=[])


@dataclass(frozen=True)
class Discovered:
    """A function's sites and its versions. Under a config whose knobs are all exact,
    ``counting`` runs: its loops go through the runtime (counted), its params are their
    defaults (no exact config gives one a value) and its endorse checks are skipped (an exact
    value needs none); ``observed`` is ``counting`` with its params going through the runtime
    too, for a run that watches every site look-up (`approxkit.runtime.Run.observed`)."""

    sites: tuple[Site, ...]
    exact: FunctionType
    approximate: FunctionType
    counting: FunctionType
    observed: FunctionType


def function_node(fn: FunctionType) -> ast.FunctionDef | ast.AsyncFunctionDef:
    """The AST of ``fn``'s definition, found in its file by its first line."""
    name = fn.__name__
    if name == "<lambda>":
        raise SourceError(f"a lambda has no source of its own, {_NO_SOURCE_HINT}")
    filename = fn.__code__.co_filename
    lines = linecache.getlines(filename, fn.__globals__)
    if not lines:
        raise SourceError(f"the source of {fn.__qualname__} ({filename}) cannot be read, {_NO_SOURCE_HINT}")
    try:
        tree = _parse("".join(lines), filename)
    except SyntaxError:
        raise SourceError(f"the source of {fn.__qualname__} in {filename} cannot be parsed, {_NO_SOURCE_HINT}") from None
    first = fn.__code__.co_firstlineno
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.name == name:
            start = node.decorator_list[0].lineno if node.decorator_list else node.lineno
            if start == first or node.lineno == first:
                return node
    raise SourceError(f"the definition of {fn.__qualname__} is not at {filename}:{first}, {_NO_SOURCE_HINT}")


_PARSED: dict[tuple[str, int], ast.Module] = {}


def _parse(text: str, filename: str) -> ast.Module:
    key = (filename, hash(text))
    tree = _PARSED.get(key)
    if tree is None:
        tree = _PARSED[key] = ast.parse(text, filename)
    return tree


def explicit_sites(fn: FunctionType, api: Mapping[str, Callable[..., Any]],
                   namespace: str) -> tuple[Site, ...]:
    """The sites of the ``ak.loop``/``ak.param``/``ak.endorse`` calls in ``fn``'s source, for
    ``@ak.approximable(discover=False)`` (plain for-loops are not sites there); `SourceError`
    when the source cannot be read."""
    return tuple(_Analysis(function_node(fn), fn, api, namespace, plain_loops=False).sites.values())


def discover(fn: FunctionType, api: Mapping[str, Callable[..., Any]],
             helpers: dict[str, Any], namespace: str) -> Discovered:
    """The sites of ``fn`` (ids ``<namespace>.<qualname>:<label>``) and its versions (see the
    module docstring and `Discovered`)."""
    node = function_node(fn)
    sites = tuple(_Analysis(node, fn, api, namespace).sites.values())

    present = frozenset(site.kind for site in sites) & APPROXIMATE
    built: dict[frozenset[str], FunctionType] = {}

    def version(routes: frozenset[str]) -> FunctionType:
        routed = routes & present  # versions that route the same sites are one
        made = built.get(routed)
        if made is None:
            copy = copy_module.deepcopy(node)
            # the root itself is not a nested scope
            _Rewriter(_Analysis(copy, fn, api, namespace), routed).generic_visit(copy)
            made = built[routed] = _compile(fn, copy, helpers if routed else {})
        return made

    return Discovered(sites, version(EXACT), version(APPROXIMATE), version(COUNTING), version(OBSERVED))


def _owner_class(qualname: str) -> str:
    parts = qualname.split(".")
    return parts[-2] if len(parts) > 1 and parts[-2] != "<locals>" else ""


def _find_code(code: CodeType, name: str) -> CodeType | None:
    """The first code object named ``name`` below ``code`` (depth first)."""
    for const in code.co_consts:
        if isinstance(const, CodeType):
            if const.co_name == name:
                return const
            found = _find_code(const, name)
            if found is not None:
                return found
    return None


def _compile(fn: FunctionType, node: ast.FunctionDef | ast.AsyncFunctionDef,
             helpers: dict[str, Any]) -> FunctionType:
    node.decorator_list = []
    node.returns = None
    for arg in (*node.args.posonlyargs, *node.args.args, *node.args.kwonlyargs,
                node.args.vararg, node.args.kwarg):
        if arg is not None:
            arg.annotation = None
    freevars = fn.__code__.co_freevars
    helper_cells = {HELPERS[name]: impl for name, impl in helpers.items()}
    params = [ast.arg(name) for name in (*freevars, *helper_cells)]
    # the function's own name stays what it was: the module's (a recursive call reaches the
    # decorated function), not a cell of the factory that the def below would make
    own_name: list[ast.stmt] = [] if node.name in freevars else [ast.Global([node.name])]
    factory = ast.FunctionDef(
        name="__approxkit_factory__",
        args=ast.arguments(posonlyargs=[], args=params, kwonlyargs=[], kw_defaults=[], defaults=[]),
        body=[*own_name, node, ast.Return(ast.Name(node.name, ast.Load()))],
        decorator_list=[],
    )
    body: ast.stmt = factory
    owner = _owner_class(fn.__qualname__)
    if owner:  # compile inside a class of the same name so private names mangle as before
        body = ast.ClassDef(name=owner, bases=[], keywords=[], body=[factory], decorator_list=[])
    for wrapper in (factory, factory.body[-1], body):
        ast.copy_location(wrapper, node)
    module = ast.fix_missing_locations(ast.Module(body=[body], type_ignores=[]))
    code = compile(module, fn.__code__.co_filename, "exec", dont_inherit=True)
    inner = _find_code(code, fn.__name__)
    if inner is None:
        raise SourceError(f"could not recompile {fn.__qualname__}: its code object was not found")
    cells: dict[str, CellType] = dict(zip(freevars, fn.__closure__ or (), strict=True))
    cells.update({name: CellType(impl) for name, impl in helper_cells.items()})
    closure = tuple(cells[name] for name in inner.co_freevars)
    new = FunctionType(inner, fn.__globals__, fn.__name__, fn.__defaults__, closure)
    new.__kwdefaults__ = fn.__kwdefaults__
    new.__qualname__ = fn.__qualname__
    new.__module__ = fn.__module__
    new.__doc__ = fn.__doc__
    new.__annotations__ = fn.__annotations__
    return new
