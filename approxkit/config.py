"""A config: which knob each site takes. JSON in and out; validated against the known sites."""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from approxkit.errors import ConfigError
from approxkit.knobs import Knob
from approxkit.sites import REGISTRY, check_site_id


class Config(Mapping[str, Knob]):
    """An immutable mapping site id -> `Knob`. Sites it does not name run exactly.

    ``Config({"robotics.astar.astar:open_scan": "modulo:0.75"})``; values may be knobs or
    their text forms. Construction checks the syntax; `validate` checks the ids and kinds
    against the registered sites (done by `ak.use`).
    """

    __slots__ = ("_knobs", "_hash", "_valid_for", "_exact")

    def __init__(self, knobs: Mapping[str, Knob | str] | None = None) -> None:
        if knobs is not None and not isinstance(knobs, Mapping):
            raise ConfigError(f"config {knobs!r} is not a mapping of site id to knob")
        items = {check_site_id(site): Knob.parse(knob) for site, knob in (knobs or {}).items()}
        self._knobs: dict[str, Knob] = dict(sorted(items.items()))
        self._hash: int | None = None
        self._valid_for = -1  # the registry version this config was last validated against
        self._exact = all(knob.is_exact for knob in self._knobs.values())

    def __getitem__(self, site_id: str) -> Knob:
        return self._knobs[site_id]

    def __iter__(self) -> Iterator[str]:
        return iter(self._knobs)

    def __len__(self) -> int:
        return len(self._knobs)

    def __hash__(self) -> int:
        if self._hash is None:
            self._hash = hash(tuple(self._knobs.items()))
        return self._hash

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Config):
            return self._knobs == other._knobs
        return NotImplemented

    def __repr__(self) -> str:
        return f"Config({ {k: str(v) for k, v in self._knobs.items()} !r})"

    def __str__(self) -> str:
        return ", ".join(f"{site}={knob}" for site, knob in self._knobs.items()) or "exact"

    @property
    def knobs(self) -> Mapping[str, Knob]:
        """The knobs as a plain mapping (shared, not copied: do not modify)."""
        return self._knobs

    @property
    def is_exact(self) -> bool:
        """True when every knob is exact (the config changes nothing)."""
        return self._exact

    def with_knob(self, site_id: str, knob: Knob | str) -> Config:
        return Config({**self._knobs, site_id: knob})

    def validate(self) -> Config:
        """Raise `ConfigError` for an unknown site id or a knob that does not fit its site."""
        if self._valid_for == REGISTRY.version:
            return self
        for site_id, knob in self._knobs.items():
            REGISTRY.get(site_id).check(knob)
        self._valid_for = REGISTRY.version
        return self

    def to_dict(self) -> dict[str, str]:
        return {site: str(knob) for site, knob in self._knobs.items()}

    def to_json(self, *, indent: int | None = 2) -> str:
        """``{"site id": "knob text", ...}`` with sorted keys."""
        return json.dumps(self.to_dict(), indent=indent, sort_keys=True)

    @classmethod
    def from_json(cls, source: str | Path) -> Config:
        """A config from JSON text or from the path of a JSON file."""
        text, origin = _read(source)
        try:
            data: Any = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConfigError(
                f"config {origin} is not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
            ) from None
        if not isinstance(data, dict):
            raise ConfigError(
                f"config {origin} must be a JSON object of site id to knob text, got {type(data).__name__}"
            )
        return cls(data)


def _read(source: str | Path) -> tuple[str, str]:
    if isinstance(source, str) and source.lstrip().startswith(("{", "[")):
        return source, "text"
    path = Path(source)
    try:
        return path.read_text(encoding="utf-8"), f"file {str(path)!r}"
    except FileNotFoundError:
        raise ConfigError(f"config file {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"config file {str(path)!r} cannot be read: {exc}") from None
