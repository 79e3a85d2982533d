"""The annotation API: ``@ak.approximable`` and the sites used inside it.

``ak.loop`` marks a perforable loop, ``ak.param`` a value knob, ``ak.endorse`` a precise
boundary whose check sends a failed approximate call back to an exact re-run. Inside a
decorated function these calls are compiled away (see `approxkit.discovery`); elsewhere (a
function without source, ``discover=False``) they work at run time, naming their site after
the calling function.
"""

from __future__ import annotations

import functools
import inspect
import sys
from collections.abc import Callable, Iterable
from types import CodeType, FunctionType
from typing import Any, TypeVar, overload

from approxkit import runtime
from approxkit.discovery import Discovered, discover, explicit_sites
from approxkit.errors import ApproxkitError, SourceError
from approxkit.knobs import ENDORSE, Value
from approxkit.sites import REGISTRY, Site, site_id_for, where_of

F = TypeVar("F", bound=Callable[..., Any])
T = TypeVar("T")


class EndorseFailure(ApproxkitError):
    """An approximate value failed its endorse check (caught by the enclosing approximable call,
    which then re-runs exactly). Seen by users only when no approximable call encloses it."""

    def __init__(self, site_id: str) -> None:
        super().__init__(
            f"endorse check at {site_id!r} failed under approximation and no @ak.approximable "
            "call encloses it to re-run exactly"
        )
        self.site_id = site_id


#: The namespace of each decorated function whose site ids do not start with its module's name,
#: by (code, module): equal code objects (the same source in two modules) compare equal.
_NAMESPACES: dict[tuple[CodeType, str | None], str] = {}


#: Modules whose frames lie between a run-time site and the function it is named after: this
#: one (the site functions), and mutmut's trampolines, which wrap every function of a module
#: under mutation testing (``make mutate``).
_PASS_THROUGH = frozenset({__name__, "mutmut.mutation.trampoline"})


def _frame_site(label: str) -> str:
    """The site ``label`` of the function that called a run-time site function."""
    frame = sys._getframe(2)  # the caller of the site function, unless a wrapper comes between
    while frame.f_globals.get("__name__") in _PASS_THROUGH and frame.f_back is not None:
        frame = frame.f_back
    code = frame.f_code
    module = frame.f_globals.get("__name__")
    namespace = _NAMESPACES.get((code, module)) or module or "__main__"
    return site_id_for(namespace, code.co_qualname, label)


def _passes(check: Callable[[Any], Any] | None, value: Any) -> bool:
    if check is None:
        return True
    try:
        return bool(check(value))
    except Exception:  # noqa: BLE001 - a check that crashes on an approximate value rejects it
        return False


# -- the helpers compiled into approximate versions (site ids are constants there) ------------
_get = runtime.CURRENT.get


def _param_at(site_id: str, default: T) -> T:
    run = _get()
    if run is not None:
        knob = run.knobs.get(site_id)
        if isinstance(knob, Value):
            return knob.x  # type: ignore[return-value]
    return default


def _endorse_at(site_id: str, value: T, check: Callable[[T], Any] | None) -> T:
    run = _get()
    if run is not None and not run.exact and not _passes(check, value):
        raise EndorseFailure(site_id)
    return value


_HELPERS: dict[str, Any] = {
    "loop": runtime.perforate,
    "get": runtime.CURRENT.get,
    "no_run": runtime.NO_RUN,
    "len": len,
    "param": _param_at,
    "endorse": _endorse_at,
}


# -- the public site functions (run-time forms) ---------------------------------------------
def loop(iterable: Iterable[T], label: str, *, permit: bool = False) -> Iterable[T]:
    """Mark a perforable loop: ``for x in ak.loop(xs, "label"):``. ``permit=True`` allows
    perforating a loop whose body can leave early (break/return/raise/yield)."""
    if runtime.CURRENT.get() is None:
        return iterable
    return runtime.perforate(iterable, _frame_site(label), permit)


def param(name: str, default: T, *, levels: Iterable[float] = (),
          bounds: tuple[float | None, float | None] = (None, None)) -> T:
    """A value knob (PowerDial-style): ``default`` when exact, ``x`` under ``ak.Value(x)``.
    ``levels`` are the values the explorer tries (a literal tuple); ``bounds`` the values a
    config may give it, ``(low, high)`` inclusive, None for no limit (checked by
    `Config.validate`)."""
    if runtime.CURRENT.get() is None:
        return default
    return _param_at(_frame_site(name), default)


def endorse(value: T, check: Callable[[T], Any] | None = None) -> T:
    """A precise boundary (EnerJ's endorse): under approximation, a value failing ``check``
    makes the enclosing approximable call re-run exactly (counted as a fallback)."""
    if runtime.CURRENT.get() is None:
        return value
    return _endorse_at(_frame_site("endorse"), value, check)


#: The site functions discovery recognises in a decorated function's source (``ak.loop`` ...).
_API: dict[str, Callable[..., Any]] = {"loop": loop, "param": param, "endorse": endorse}


# -- the decorator ----------------------------------------------------------------------------
@overload
def approximable(fn: F, /) -> F: ...
@overload
def approximable(*, discover: bool = True, namespace: str | None = None) -> Callable[[F], F]: ...


def approximable(
    fn: F | None = None, /, *, discover: bool = True, namespace: str | None = None
) -> F | Callable[[F], F]:
    """Mark a function whose inner sites may be approximated (ACCEPT's APPROX).

    Its plain ``for`` loops become sites ``<module>.<qualname>:for_<target>`` (a loop that can
    leave early is listed with its blocker and not perforated); ``ak.loop``/``ak.param``/
    ``ak.endorse`` calls are sites too. With no config active the user's code runs unchanged.
    ``namespace`` replaces ``<module>`` in the site ids, so that configs naming them stay valid
    when the function moves to another module (``namespace="robotics.astar"``).
    """
    if namespace is not None and not (
        isinstance(namespace, str) and namespace and all(p.isidentifier() for p in namespace.split("."))
    ):
        raise ApproxkitError(
            f"namespace {namespace!r} is not allowed; allowed: a dotted name like 'package.module'"
        )
    if fn is None:
        return functools.partial(_decorate, discover=discover, namespace=namespace)
    return _decorate(fn, discover=discover, namespace=namespace)


def _decorate(fn: F, *, discover: bool, namespace: str | None = None) -> F:
    if not isinstance(fn, FunctionType):
        raise ApproxkitError(f"@ak.approximable needs a plain function, got {fn!r}")
    prefix = namespace or fn.__module__
    function_id = f"{prefix}.{fn.__qualname__}"
    if prefix != fn.__module__:
        _NAMESPACES[fn.__code__, fn.__module__] = prefix
    if discover:
        found = _discover(fn, prefix)
        versions = found.exact, found.approximate, found.counting, found.observed
        found_sites = found.sites
    else:
        versions = fn, fn, fn, fn
        found_sites = _explicit_sites(fn, prefix)
    _refuse_generators_that_endorse(fn, found_sites)
    if not discover and not any(s.kind == ENDORSE for s in found_sites):
        # a run-time ak.endorse may sit in code whose source cannot be read
        where = where_of(fn.__code__.co_filename, fn.__code__.co_firstlineno)
        found_sites += (Site(site_id_for(prefix, fn.__qualname__, "endorse"), ENDORSE, where),)
    for site in found_sites:
        REGISTRY.add(site, fn.__module__)
    wrapped = _wrapper(fn, function_id, *versions)
    wrapped.__approxkit_function__ = function_id  # type: ignore[attr-defined]
    return wrapped  # type: ignore[return-value]


_WRAPPER = """
def factory({p}get, {p}exact, {p}approx, {p}counting, {p}observed, {p}id, {p}failure, {p}rerun):
    {async_}def wrapper({params}):
        {p}run = {p}get()
        if {p}run is None:
            return {await_}{p}exact({args})
        if {p}run.exact:
            if {p}run.observed:
                return {observed}
            return {await_}{p}counting({args})
        try:
            return {await_}{p}approx({args})
        except {p}failure as {p}caught:
            return {await_}{p}rerun({p}run, {p}caught, {p}exact, {args})
    return wrapper
"""


def _wrapper(fn: FunctionType, function_id: str, exact_fn: Callable[..., Any],
             approx_fn: Callable[..., Any], counting_fn: Callable[..., Any],
             observed_fn: Callable[..., Any]) -> Callable[..., Any]:
    """The decorated function: it runs ``exact_fn`` with no config active, ``counting_fn``
    directly under an all-exact config (``observed_fn`` through `Run.call` when the run
    observes its sites, see `Run.observed`), else ``approx_fn``, re-run exactly after an
    endorse failure. Made with ``fn``'s own parameters (defaults copied), so a call costs no
    packing into ``*args, **kwargs`` and back."""
    code = fn.__code__
    names = code.co_varnames
    n_pos, n_posonly, n_kwonly = code.co_argcount, code.co_posonlyargcount, code.co_kwonlyargcount
    varargs = names[n_pos + n_kwonly] if code.co_flags & inspect.CO_VARARGS else None
    varkw = names[n_pos + n_kwonly + bool(varargs)] if code.co_flags & inspect.CO_VARKEYWORDS else None
    kwonly = names[n_pos:n_pos + n_kwonly]
    params = [*names[:n_posonly], *(["/"] if n_posonly else []), *names[n_posonly:n_pos],
              *([f"*{varargs}"] if varargs else ["*"] if kwonly else []), *kwonly,
              *([f"**{varkw}"] if varkw else [])]
    args = [*names[:n_pos], *([f"*{varargs}"] if varargs else []), *(f"{k}={k}" for k in kwonly),
            *([f"**{varkw}"] if varkw else [])]
    prefix = "_ak_"
    while any(name.startswith(prefix) for name in names):  # the wrapper's own names stay apart
        prefix += "_"
    is_async = inspect.iscoroutinefunction(fn)
    forwarded = ", ".join(args)
    observed = (f"await {prefix}observed({forwarded})" if is_async  # not timed by Run.call
                else f"{prefix}run.call({prefix}id, {prefix}observed, {forwarded})")
    source = _WRAPPER.format(p=prefix, params=", ".join(params), args=forwarded, observed=observed,
                             async_="async " if is_async else "", await_="await " if is_async else "")
    namespace: dict[str, Any] = {}
    exec(compile(source, f"<approxkit wrapper of {fn.__qualname__}>", "exec"), namespace)  # noqa: S102
    rerun = _rerun_exactly_async if is_async else _rerun_exactly
    wrapper = namespace["factory"](runtime.CURRENT.get, exact_fn, approx_fn, counting_fn, observed_fn,
                                   function_id, EndorseFailure, rerun)
    wrapper.__defaults__ = fn.__defaults__
    wrapper.__kwdefaults__ = fn.__kwdefaults__
    return functools.update_wrapper(wrapper, fn)


def _rerun_exactly(run: runtime.Run, failure: EndorseFailure, exact_fn: Callable[..., T], /,
                   *args: Any, **kwargs: Any) -> T:
    """After an endorse failure: count the fallback and run ``exact_fn`` with no config."""
    run.counts(failure.site_id).fallbacks += 1
    token = runtime.CURRENT.set(None)
    try:
        return exact_fn(*args, **kwargs)
    finally:
        runtime.CURRENT.reset(token)


async def _rerun_exactly_async(run: runtime.Run, failure: EndorseFailure, exact_fn: Callable[..., Any], /,
                               *args: Any, **kwargs: Any) -> Any:
    """`_rerun_exactly` of a coroutine function (awaited with no config in force)."""
    run.counts(failure.site_id).fallbacks += 1
    token = runtime.CURRENT.set(None)
    try:
        return await exact_fn(*args, **kwargs)
    finally:
        runtime.CURRENT.reset(token)


def _explicit_sites(fn: FunctionType, prefix: str) -> tuple[Site, ...]:
    """``discover=False``: the explicit site calls of the source where it can be read, so
    configs can name them before the first call (the sites of a function without readable
    source are made known by `ak.declare`)."""
    try:
        return explicit_sites(fn, _API, prefix)
    except SourceError:
        return ()


def _refuse_generators_that_endorse(fn: FunctionType, sites: tuple[Site, ...]) -> None:
    """A generator has handed out values by the time its endorse check fails, so it cannot be
    re-run exactly: refuse it at decoration rather than fail later."""
    if not (inspect.isgeneratorfunction(fn) or inspect.isasyncgenfunction(fn)):
        return
    endorsed = [s.id for s in sites if s.kind == ENDORSE]
    if endorsed:
        kind = "an async generator" if inspect.isasyncgenfunction(fn) else "a generator"
        raise ApproxkitError(
            f"@ak.approximable cannot re-run {kind} exactly: {fn.__qualname__} yields values "
            f"before its endorse check ({endorsed[0]}) could fail; endorse the values where "
            "they are consumed instead (allowed: ak.endorse in plain and async def functions)"
        )


_CACHE: dict[tuple[CodeType, str | None, str], Discovered] = {}


def _discover(fn: FunctionType, namespace: str) -> Discovered:
    """Discovery of a function without a closure is cached per code object, module and
    namespace (a closure's versions must be built with its own cells each time; equal code in
    another module has other globals)."""
    if fn.__code__.co_freevars:
        return discover(fn, _API, _HELPERS, namespace)
    key = (fn.__code__, fn.__module__, namespace)
    found = _CACHE.get(key)
    if found is None:
        found = _CACHE[key] = discover(fn, _API, _HELPERS, namespace)
    return found
