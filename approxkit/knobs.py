"""Knobs: the levels an approximation site can take, with a text form for the CLI and JSON.

Text forms: ``exact``, ``modulo:0.75``, ``modulo:0.75:global``, ``truncate:0.3:end``,
``random:0.2:seed=1``, ``memo:0.01``, ``bits:10``, ``value:1.5``. ``Knob.parse(str(k)) == k``.

A rate is read as a fraction p/q (`rate_fraction`): the nearest to it with q <= 10**6, so
every rate with up to six decimals is its decimal exactly (``0.29`` is 29/100), ``1/3`` is 1/3
and ``0.1 + 0.2`` is 3/10. ``floor(m * p / q)`` is then exact integer arithmetic, and a keep
pattern repeats within at most a million iterations, whatever float the rate was computed as.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache
from typing import ClassVar

from approxkit.errors import ConfigError

TEXT_FORMS = (
    "exact, modulo:RATE[:loop|:global], truncate:RATE[:start|:end], random:RATE[:seed=N], "
    "memo:TOLERANCE, bits:N, value:X"
)
MAX_MANTISSA_BITS = 52
MAX_DENOMINATOR = 10**6  # the largest denominator of the fraction a rate is read as


def _check_rate(rate: object, kind: str) -> float:
    if isinstance(rate, bool) or not isinstance(rate, int | float):
        raise ConfigError(f"{kind} rate {rate!r} is not a number; allowed: 0 <= rate < 1")
    if not (0 <= rate < 1) or math.isnan(rate):
        raise ConfigError(f"{kind} rate {rate!r} is out of range; allowed: 0 <= rate < 1")
    return float(rate)


@lru_cache(maxsize=1024)
def rate_fraction(rate: float) -> Fraction:
    """The fraction p/q a rate is read as: the nearest to ``rate`` with q <= `MAX_DENOMINATOR`
    (``0.29`` is 29/100, ``1/3`` is 1/3, ``0.1 + 0.2`` is 3/10), kept below 1 so that the first
    iteration always runs (a rate within 1e-6 of 1 is 999999/1000000)."""
    frac = Fraction(float(rate)).limit_denominator(MAX_DENOMINATOR)
    return frac if frac < 1 else Fraction(MAX_DENOMINATOR - 1, MAX_DENOMINATOR)


def _fmt(x: float) -> str:
    return repr(float(x)) if not float(x).is_integer() else str(int(x)) if abs(x) < 1e16 else repr(x)


class Knob:
    """Base class of all knobs. Subclasses are frozen dataclasses with a text form."""

    kind: ClassVar[str]
    site_kinds: ClassVar[frozenset[str]]  # the site kinds this knob may be applied to

    @property
    def is_exact(self) -> bool:
        return False

    @staticmethod
    def parse(text: str | Knob) -> Knob:
        """Parse a knob's text form (see the module docstring); a `Knob` passes through."""
        if isinstance(text, Knob):
            return text
        if not isinstance(text, str):
            raise ConfigError(f"knob {text!r} is not text; allowed forms: {TEXT_FORMS}")
        parts = text.strip().split(":")
        head = parts[0].lower()
        parser = _PARSERS.get(head)
        if parser is None:
            raise ConfigError(f"unknown knob {text!r}; allowed forms: {TEXT_FORMS}")
        try:
            return parser(parts[1:])
        except (ValueError, IndexError) as exc:
            if isinstance(exc, ConfigError):
                raise ConfigError(f"bad knob {text!r}: {exc}") from None
            raise ConfigError(f"bad knob {text!r}; allowed forms: {TEXT_FORMS}") from None


LOOP = "loop"
MEMO = "memo"
PRECISION = "precision"
PARAM = "param"
ENDORSE = "endorse"
SITE_KINDS = (LOOP, MEMO, PRECISION, PARAM, ENDORSE)


@dataclass(frozen=True)
class Exact(Knob):
    """Run the site exactly (the default for every site). There is one instance, so native
    sites can test ``knob is EXACT`` cheaply."""

    kind: ClassVar[str] = "exact"
    site_kinds: ClassVar[frozenset[str]] = frozenset(SITE_KINDS)
    _instance: ClassVar[Exact | None] = None

    def __new__(cls) -> Exact:
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    @property
    def is_exact(self) -> bool:
        return True

    def __str__(self) -> str:
        return "exact"


@dataclass(frozen=True)
class RateKnob(Knob):
    """Base of the loop knobs that drop a fraction ``rate`` of the iterations (Modulo, Truncate,
    Random): ``0 <= rate < 1``, exact at rate 0, and the rate as an exact `Fraction`."""

    rate: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "rate", _check_rate(self.rate, self.kind))

    @property
    def is_exact(self) -> bool:
        return self.rate == 0

    @property
    def fraction(self) -> Fraction:
        """The rate as the fraction approxkit and native sites apply (see `rate_fraction`):
        ``0.29`` is ``Fraction(29, 100)``, ``1/3`` is ``Fraction(1, 3)``."""
        return rate_fraction(self.rate)


@dataclass(frozen=True)
class Modulo(RateKnob):
    """Skip exactly ``floor(m*rate)`` of the first m iterations, spread evenly; the first runs.

    ``scope="loop"`` restarts the count at every loop entry; ``scope="global"`` keeps counting
    across entries (for short loops entered often).
    """

    scope: str = "loop"
    kind: ClassVar[str] = "modulo"
    site_kinds: ClassVar[frozenset[str]] = frozenset({LOOP})

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.scope not in ("loop", "global"):
            raise ConfigError(f"modulo scope {self.scope!r} is unknown; allowed: loop, global")

    def __str__(self) -> str:
        tail = ":global" if self.scope == "global" else ""
        return f"modulo:{_fmt(self.rate)}{tail}"


@dataclass(frozen=True)
class Truncate(RateKnob):
    """Of m iterations run only the first (``keep="start"``) or last (``keep="end"``) ``m - floor(m*rate)``."""

    keep: str = "start"
    kind: ClassVar[str] = "truncate"
    site_kinds: ClassVar[frozenset[str]] = frozenset({LOOP})

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.keep not in ("start", "end"):
            raise ConfigError(f"truncate keep {self.keep!r} is unknown; allowed: start, end")

    def __str__(self) -> str:
        tail = ":end" if self.keep == "end" else ""
        return f"truncate:{_fmt(self.rate)}{tail}"


@dataclass(frozen=True)
class Random(RateKnob):
    """Skip each iteration with probability ``rate``, reproducibly for a given ``seed``."""

    seed: int = 0
    kind: ClassVar[str] = "random"
    site_kinds: ClassVar[frozenset[str]] = frozenset({LOOP})

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"random seed {self.seed!r} is not allowed; allowed: an integer >= 0")

    def __str__(self) -> str:
        tail = f":seed={self.seed}" if self.seed else ""
        return f"random:{_fmt(self.rate)}{tail}"


@dataclass(frozen=True)
class Memo(Knob):
    """Approximate memoization: numeric inputs are quantised to multiples of ``tolerance``."""

    tolerance: float
    kind: ClassVar[str] = "memo"
    site_kinds: ClassVar[frozenset[str]] = frozenset({MEMO})

    def __post_init__(self) -> None:
        t = self.tolerance
        if isinstance(t, bool) or not isinstance(t, int | float) or not (t >= 0 and math.isfinite(t)):
            raise ConfigError(f"memo tolerance {t!r} is not allowed; allowed: a finite number >= 0")
        object.__setattr__(self, "tolerance", float(t))

    def __str__(self) -> str:
        return f"memo:{_fmt(self.tolerance)}"


@dataclass(frozen=True)
class Bits(Knob):
    """Precision scaling: floats keep ``n`` mantissa bits (0 to 52)."""

    n: int
    kind: ClassVar[str] = "bits"
    site_kinds: ClassVar[frozenset[str]] = frozenset({PRECISION})

    def __post_init__(self) -> None:
        n = self.n
        if isinstance(n, bool) or not isinstance(n, int) or not (0 <= n <= MAX_MANTISSA_BITS):
            raise ConfigError(
                f"bits {n!r} is not allowed; allowed: an integer from 0 to {MAX_MANTISSA_BITS}"
            )

    @property
    def is_exact(self) -> bool:
        return self.n == MAX_MANTISSA_BITS

    def __str__(self) -> str:
        return f"bits:{self.n}"


@dataclass(frozen=True)
class Value(Knob):
    """A value knob for an `ak.param` site (PowerDial-style): the parameter takes ``x``."""

    x: float = field()
    kind: ClassVar[str] = "value"
    site_kinds: ClassVar[frozenset[str]] = frozenset({PARAM})

    def __post_init__(self) -> None:
        x = self.x
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
            raise ConfigError(f"value {x!r} is not allowed; allowed: a finite number")

    def __str__(self) -> str:
        return f"value:{_fmt(self.x)}"


def _number(text: str) -> float:
    value = float(text)
    return int(value) if value.is_integer() and "." not in text and "e" not in text.lower() else value


def _no_extra(args: list[str], allowed: int) -> None:
    if len(args) > allowed:
        raise ConfigError(f"unexpected {':'.join(args[allowed:])!r}")


def _parse_modulo(args: list[str]) -> Knob:
    _no_extra(args, 2)
    return Modulo(float(args[0]), args[1] if len(args) > 1 else "loop")


def _parse_truncate(args: list[str]) -> Knob:
    _no_extra(args, 2)
    return Truncate(float(args[0]), args[1] if len(args) > 1 else "start")


def _parse_random(args: list[str]) -> Knob:
    _no_extra(args, 2)
    seed = 0
    if len(args) > 1:
        key, _, value = args[1].partition("=")
        if key != "seed" or not value:
            raise ConfigError(f"expected seed=N, got {args[1]!r}")
        seed = int(value)
    return Random(float(args[0]), seed)


def _parse_exact(args: list[str]) -> Knob:
    _no_extra(args, 0)
    return Exact()


def _parse_memo(args: list[str]) -> Knob:
    _no_extra(args, 1)
    return Memo(float(args[0]))


def _parse_bits(args: list[str]) -> Knob:
    _no_extra(args, 1)
    return Bits(int(args[0]))


def _parse_value(args: list[str]) -> Knob:
    _no_extra(args, 1)
    return Value(_number(args[0]))


_PARSERS = {
    "exact": _parse_exact,
    "modulo": _parse_modulo,
    "truncate": _parse_truncate,
    "random": _parse_random,
    "memo": _parse_memo,
    "bits": _parse_bits,
    "value": _parse_value,
}
