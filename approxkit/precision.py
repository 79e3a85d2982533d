"""Precision scaling: floats and numpy float arrays keep only ``bits`` mantissa bits."""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable, Iterable
from typing import Any, TypeVar, overload

import numpy as np

from approxkit import runtime
from approxkit.errors import ConfigError
from approxkit.knobs import MAX_MANTISSA_BITS, PRECISION, Bits
from approxkit.sites import DEFAULT_LEVELS, REGISTRY, Site, check_site_id, where_of

F = TypeVar("F", bound=Callable[..., Any])
_UINT = {2: np.uint16, 4: np.uint32, 8: np.uint64}


def scale(x: Any, bits: int) -> Any:
    """``x`` rounded to ``bits`` mantissa bits (round half away from zero on the magnitude).

    Works on Python floats, numpy floating scalars and arrays of float16/32/64; ints and other
    values are returned unchanged (they are exact). Infinities and NaN are kept.
    """
    if isinstance(bits, bool) or not isinstance(bits, int) or not 0 <= bits <= MAX_MANTISSA_BITS:
        raise ConfigError(f"bits {bits!r} is not allowed; allowed: an integer from 0 to {MAX_MANTISSA_BITS}")
    if isinstance(x, float):
        return float(_scale_array(np.array([x]), bits)[0])
    if isinstance(x, np.floating):
        return _scale_array(np.array([x]), bits)[0]
    if isinstance(x, np.ndarray) and x.dtype.kind == "f":
        return _scale_array(x, bits)
    return x


def _scale_array(a: np.ndarray, bits: int) -> np.ndarray:
    drop = np.finfo(a.dtype).nmant - bits
    if drop <= 0:
        return a.copy()
    uint = _UINT[a.dtype.itemsize]
    raw = np.ascontiguousarray(a).view(uint)
    half = uint(1 << (drop - 1))
    mask = uint(~((1 << drop) - 1) & ((1 << (8 * a.dtype.itemsize)) - 1))
    rounded = (raw + half) & mask  # a carry into the exponent is the correct rounding up
    return np.where(np.isfinite(a), rounded, raw).view(a.dtype).reshape(a.shape)


@overload
def precision(fn: F, /) -> F: ...
@overload
def precision(*, site: str | None = None, args: Iterable[str] = (),
              levels: Iterable[int] = ()) -> Callable[[F], F]: ...


def precision(fn: F | None = None, /, *, site: str | None = None, args: Iterable[str] = (),
              levels: Iterable[int] = ()) -> F | Callable[[F], F]:
    """Scale the precision of ``fn``'s float arguments under ``ak.Bits(n)``.

    ``args`` names the arguments to scale (all of them when empty); the site id defaults to
    ``<module>.<qualname>:precision``.
    """
    names = tuple(args)
    knobs = tuple(Bits(n) for n in levels) or DEFAULT_LEVELS[PRECISION]

    def decorate(func: F) -> F:
        site_id = check_site_id(site or f"{func.__module__}.{func.__qualname__}:precision")
        signature = inspect.signature(func)
        unknown = [n for n in names if n not in signature.parameters]
        if unknown:
            raise ConfigError(
                f"ak.precision(args=...) names {unknown!r}, which {func.__qualname__} does not "
                f"take; allowed: {list(signature.parameters)}"
            )
        code = func.__code__
        REGISTRY.add(Site(site_id, PRECISION, where_of(code.co_filename, code.co_firstlineno), knobs))
        get = runtime.CURRENT.get

        @functools.wraps(func)
        def wrapper(*a: Any, **kw: Any) -> Any:
            run = get()
            if run is None:
                return func(*a, **kw)
            knob = run.knobs.get(site_id)
            if not isinstance(knob, Bits):
                return run.call(site_id, func, *a, **kw) if run.observed else func(*a, **kw)
            bound = signature.bind(*a, **kw)
            for name, value in bound.arguments.items():
                if not names or name in names:
                    bound.arguments[name] = scale(value, knob.n)
            run.counts(site_id).entries += 1
            return func(*bound.args, **bound.kwargs)

        return wrapper  # type: ignore[return-value]

    return decorate(fn) if fn is not None else decorate
