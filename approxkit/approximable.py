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


_HELPERS: dict[str, Callable[..., Any]] = {
    "loop": runtime.perforate,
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
        exact_fn, approx_fn, counting_fn = found.exact, found.approximate, found.counting
        found_sites = found.sites
    else:
        exact_fn = approx_fn = counting_fn = fn
        found_sites = _explicit_sites(fn, prefix)
    _refuse_generators_that_endorse(fn, found_sites)
    if not discover and not any(s.kind == ENDORSE for s in found_sites):
        # a run-time ak.endorse may sit in code whose source cannot be read
        where = where_of(fn.__code__.co_filename, fn.__code__.co_firstlineno)
        found_sites += (Site(site_id_for(prefix, fn.__qualname__, "endorse"), ENDORSE, where),)
    for site in found_sites:
        REGISTRY.add(site, fn.__module__)
    get = runtime.CURRENT.get

    if inspect.iscoroutinefunction(fn):
        @functools.wraps(fn)
        async def coroutine_wrapper(*args: Any, **kwargs: Any) -> Any:
            run = get()
            if run is None:
                return await exact_fn(*args, **kwargs)
            if run.exact:
                return await counting_fn(*args, **kwargs)
            try:
                return await approx_fn(*args, **kwargs)
            except EndorseFailure as failure:
                run.counts(failure.site_id).fallbacks += 1
                token = runtime.CURRENT.set(None)
                try:
                    return await exact_fn(*args, **kwargs)
                finally:
                    runtime.CURRENT.reset(token)

        wrapped: Callable[..., Any] = coroutine_wrapper
    else:
        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            run = get()
            if run is None:
                return exact_fn(*args, **kwargs)
            if run.exact:
                return run.call(function_id, counting_fn, *args, **kwargs)
            try:
                return approx_fn(*args, **kwargs)
            except EndorseFailure as failure:
                run.counts(failure.site_id).fallbacks += 1
                token = runtime.CURRENT.set(None)
                try:
                    return exact_fn(*args, **kwargs)
                finally:
                    runtime.CURRENT.reset(token)

        wrapped = wrapper

    wrapped.__approxkit_function__ = function_id  # type: ignore[attr-defined]
    return wrapped  # type: ignore[return-value]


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
