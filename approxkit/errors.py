"""Typed errors a user can cause. The CLI turns every `ApproxkitError` into one line and exit 2."""

from __future__ import annotations


class ApproxkitError(Exception):
    """Base class for errors caused by bad input: a bad config, target, workload or file."""


class ConfigError(ApproxkitError, ValueError):
    """A config, knob or site id is malformed, unknown, or does not fit the site it names."""


class SourceError(ApproxkitError):
    """The source of a function cannot be read, so its loops cannot be discovered."""


class TargetError(ApproxkitError):
    """A CLI target (``module`` or ``module:attribute``) cannot be imported or resolved."""
