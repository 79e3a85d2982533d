"""Numbers in sentences, for every robotics output: counts with their noun in the right number."""

from __future__ import annotations


def plural(count: int, noun: str, many: str | None = None) -> str:
    """``1 scenario``, ``2 scenarios``, ``1,000 induced conflicts``; ``many`` for irregular nouns."""
    return f"{count:,} {noun if count == 1 else many or noun + 's'}"
