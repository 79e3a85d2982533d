"""Typed errors a user can cause while measuring energy.

Every error here subclasses `EnergyError` (a `ValueError`); the ``approxkit`` CLI turns each
into one line on stderr and exit code 2.
"""

from __future__ import annotations


class EnergyError(ValueError):
    """Base class: bad arguments, or a meter asked for that cannot measure here."""


class MeterUnavailableError(EnergyError):
    """The requested meter cannot measure on this machine; the message says why and what helps."""


class CounterError(EnergyError):
    """An energy counter could not be read, or gave a value that cannot be trusted."""


class CounterWrapError(CounterError):
    """A window was so long that the energy counter may have wrapped more than once."""
