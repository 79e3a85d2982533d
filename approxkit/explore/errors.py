"""Errors of the explorer a user can cause: a bad space or workload, a corrupt or foreign store."""

from __future__ import annotations

from approxkit.errors import ApproxkitError


class ExploreError(ApproxkitError):
    """The study cannot run as asked: no sites, no levels, a workload whose exact run fails."""


class StoreError(ApproxkitError):
    """The results store is corrupt, foreign (not an approxkit store) or of an unknown schema."""
