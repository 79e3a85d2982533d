"""Approximate memoization: reuse a cached result for inputs that quantise to the same key."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable
from typing import Any, TypeVar, overload

import numpy as np

from approxkit import runtime
from approxkit.knobs import MEMO, Knob, Memo
from approxkit.sites import REGISTRY, Site, check_site_id, where_of

F = TypeVar("F", bound=Callable[..., Any])


class _Unhashable(Exception):
    pass


def quantise(value: Any, tolerance: float) -> Any:
    """A hashable key for ``value``: numbers (and numpy arrays, tuples and lists of them) are
    rounded to multiples of ``tolerance`` (exact when 0); other values are used as they are."""
    if isinstance(value, bool) or value is None or isinstance(value, str | bytes):
        return value
    if isinstance(value, int | float | np.integer | np.floating):
        if tolerance == 0 or (isinstance(value, float | np.floating) and not math.isfinite(value)):
            return float(value) if isinstance(value, float | np.floating) else int(value)
        return round(float(value) / tolerance)
    if isinstance(value, np.ndarray):
        if tolerance == 0 or value.dtype.kind not in "fiu":
            return (value.shape, value.dtype.str, value.tobytes())
        return (value.shape, "q", np.round(value / tolerance).astype(np.int64).tobytes())
    if isinstance(value, tuple | list):
        return (type(value).__name__, tuple(quantise(v, tolerance) for v in value))
    try:
        hash(value)
    except TypeError:
        raise _Unhashable from None
    return value


@overload
def memoize(fn: F, /) -> F: ...
@overload
def memoize(*, site: str | None = None, maxsize: int = 4096,
            levels: Iterable[float] = ()) -> Callable[[F], F]: ...


def memoize(fn: F | None = None, /, *, site: str | None = None, maxsize: int = 4096,
            levels: Iterable[float] = ()) -> F | Callable[[F], F]:
    """Approximate memoization of ``fn`` under ``ak.Memo(tolerance)``; exact calls otherwise.

    The cache lives for one ``ak.use`` block and keeps at most ``maxsize`` results (least
    recently used go first). The site id defaults to ``<module>.<qualname>:memo``.
    """
    if isinstance(maxsize, bool) or not isinstance(maxsize, int) or maxsize < 1:
        from approxkit.errors import ConfigError

        raise ConfigError(f"memoize maxsize {maxsize!r} is not allowed; allowed: an integer >= 1")
    tolerances = tuple(Memo(t) for t in levels) or (Memo(0.0),)

    def decorate(func: F) -> F:
        site_id = check_site_id(site or f"{func.__module__}.{func.__qualname__}:memo")
        code = getattr(func, "__code__", None)
        where = where_of(code.co_filename, code.co_firstlineno) if code else "<unknown>:0"
        REGISTRY.add(Site(site_id, MEMO, where, tolerances))
        get = runtime.CURRENT.get

        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            run = get()
            if run is None:
                return func(*args, **kwargs)
            knob: Knob | None = run.knobs.get(site_id)
            if not isinstance(knob, Memo):
                return run.call(site_id, func, *args, **kwargs) if run.observed else func(*args, **kwargs)
            counts = run.counts(site_id)
            try:
                key = (quantise(args, knob.tolerance),
                       tuple(sorted((k, quantise(v, knob.tolerance)) for k, v in kwargs.items())))
            except _Unhashable:
                counts.misses += 1
                return func(*args, **kwargs)
            cache = run.memo_cache(site_id)
            if key in cache:
                cache.move_to_end(key)
                counts.hits += 1
                return cache[key]
            counts.misses += 1
            result = cache[key] = func(*args, **kwargs)
            if len(cache) > maxsize:
                cache.popitem(last=False)
            return result

        return wrapper  # type: ignore[return-value]

    return decorate(fn) if fn is not None else decorate
