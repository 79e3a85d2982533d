"""Sites: the places in a program that may be approximated, and the registry that knows them.

A site id is ``"<module>.<qualname>:<label>"``. Sites are registered when their function is
decorated (`ak.approximable`, `ak.memoize`, `ak.precision`) or declared (`ak.declare`) and are
looked up by configs, the explorer and ``approxkit sites``.
"""

from __future__ import annotations

import difflib
import importlib
import os
import sys
import threading
from collections.abc import Iterable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from approxkit.errors import ConfigError, TargetError
from approxkit.knobs import (
    ENDORSE,
    LOOP,
    MEMO,
    PARAM,
    PRECISION,
    SITE_KINDS,
    Bits,
    Knob,
    Modulo,
    Value,
)

#: The perforation rates a loop site is explored at unless it names its own levels.
DEFAULT_LOOP_RATES = (0.2, 0.25, 0.33, 0.5, 0.6, 0.75, 0.8, 0.83, 0.85, 0.88)
DEFAULT_LEVELS: dict[str, tuple[Knob, ...]] = {
    LOOP: tuple(Modulo(r) for r in DEFAULT_LOOP_RATES),
    PRECISION: tuple(Bits(n) for n in (4, 8, 12, 16, 23)),
    MEMO: (),
    PARAM: (),
    ENDORSE: (),
}
KNOBS_FOR_KIND = {
    LOOP: "exact, modulo, truncate, random",
    MEMO: "exact, memo",
    PRECISION: "exact, bits",
    PARAM: "exact, value",
    ENDORSE: "exact only (an endorse point is a precise boundary, not a knob)",
}


@dataclass(frozen=True)
class Site:
    """One approximation site: its id, kind, source location, the levels worth trying, and
    the reasons (``blockers``) it is not approximated unless permitted."""

    id: str
    kind: str
    where: str
    levels: tuple[Knob, ...] = ()
    blockers: tuple[str, ...] = ()
    bounds: tuple[float | None, float | None] = (None, None)  # a param site's allowed values

    @property
    def function(self) -> str:
        return self.id.rpartition(":")[0]

    @property
    def label(self) -> str:
        return self.id.rpartition(":")[2]

    def check(self, knob: Knob) -> None:
        """Raise `ConfigError` unless ``knob`` may be applied to this site."""
        if self.kind not in knob.site_kinds:
            raise ConfigError(
                f"knob {str(knob)!r} cannot be applied to {self.kind} site {self.id!r}; "
                f"{self.kind} sites take: {KNOBS_FOR_KIND[self.kind]}"
            )
        lo, hi = self.bounds
        if isinstance(knob, Value) and ((lo is not None and knob.x < lo)
                                        or (hi is not None and knob.x > hi)):
            allowed = " and ".join(f"{op} {v:g}" for op, v in ((">=", lo), ("<=", hi)) if v is not None)
            raise ConfigError(
                f"knob {str(knob)!r} is outside what param site {self.id!r} allows; allowed: "
                f"values {allowed}"
            )
        if self.blockers and not knob.is_exact:
            raise ConfigError(
                f"loop site {self.id!r} can leave early ({', '.join(self.blockers)}) and is not "
                "perforated; wrap its iterable in ak.loop(..., permit=True) to allow it"
            )


def check_site_id(site_id: object) -> str:
    """Raise `ConfigError` unless ``site_id`` has the form ``module.qualname:label``."""
    if not isinstance(site_id, str):
        raise ConfigError(f"site id {site_id!r} is not text; expected 'module.function:label'")
    function, sep, label = site_id.rpartition(":")
    if not sep or not function or not label:
        raise ConfigError(f"site id {site_id!r} is malformed; expected 'module.function:label'")
    return site_id


def site_id_for(module: str, qualname: str, label: str) -> str:
    return f"{module}.{qualname}:{label}"


def where_of(filename: str | None, lineno: int) -> str:
    """``file:line`` with the file relative to the working directory when it lies below it."""
    if not filename:
        return f"<unknown>:{lineno}"
    try:
        rel = os.path.relpath(filename)
    except ValueError:
        rel = filename
    return f"{filename if rel.startswith('..') else rel}:{lineno}"


def caller_where(depth: int = 2) -> str:
    frame = sys._getframe(depth)
    return where_of(frame.f_code.co_filename, frame.f_lineno)


class Registry:
    """Every known site by id, and the module that registered it. Re-registering an id (a
    module reload) replaces it."""

    def __init__(self) -> None:
        self._sites: dict[str, Site] = {}
        self._module: dict[str, str] = {}  # site id -> the module that registered it
        self._lock = threading.Lock()
        self.version = 0  # bumped on every change, so validated configs know when to recheck

    def add(self, site: Site, module: str | None = None) -> Site:
        """Register ``site``; ``module`` is where it is defined when its id does not say so
        (a declared site, a function with a ``namespace``)."""
        check_site_id(site.id)
        if site.kind not in SITE_KINDS:
            raise ConfigError(f"site kind {site.kind!r} is unknown; allowed: {', '.join(SITE_KINDS)}")
        if not site.blockers:
            for level in site.levels:
                site.check(level)
        with self._lock:
            self._sites[site.id] = site
            if module is None:
                self._module.pop(site.id, None)
            else:
                self._module[site.id] = module
            self.version += 1
        return site

    def get(self, site_id: str) -> Site:
        site = self._sites.get(site_id)
        if site is None:
            check_site_id(site_id)
            close = difflib.get_close_matches(site_id, list(self._sites), n=3)
            hint = f"; did you mean {', '.join(map(repr, close))}?" if close else (
                "; import the module that defines it first (known sites: "
                f"{len(self._sites)})"
            )
            raise ConfigError(f"unknown site id {site_id!r}{hint}")
        return site

    def under(self, prefix: str) -> list[Site]:
        """Sites whose function lies in module/function ``prefix`` or below it, by their id or
        by the module that registered them."""

        def below(name: str) -> bool:
            return name == prefix or name.startswith(prefix + ".")

        return sorted(
            (s for s in self._sites.values()
             if below(s.function) or below(self._module.get(s.id, ""))),
            key=lambda s: s.id,
        )

    def all(self) -> list[Site]:
        return sorted(self._sites.values(), key=lambda s: s.id)


REGISTRY = Registry()


def declare(site_id: str, kind: str, levels: Iterable[Knob | str] = ()) -> Site:
    """Register a native site that compiled code implements itself (see `active`, `record`)."""
    parsed = tuple(Knob.parse(level) for level in levels)
    site = Site(check_site_id(site_id), kind, caller_where(), parsed or DEFAULT_LEVELS.get(kind, ()))
    return REGISTRY.add(site, sys._getframe(1).f_globals.get("__name__"))


def resolve_target(target: str | ModuleType | Any) -> tuple[str, Any]:
    """A target (module, function, or text ``module`` / ``module:function``) as
    (site-id prefix, object). Raises `TargetError` naming what could not be found."""
    if isinstance(target, ModuleType):
        return target.__name__, target
    if not isinstance(target, str):
        meta = getattr(target, "__approxkit_function__", None)
        if meta is not None:
            return meta, target
        from approxkit.workload import Workload

        if isinstance(target, Workload):  # its sites: see `sites`
            return getattr(target.run, "__module__", None) or "", target
        name = getattr(target, "__qualname__", None)
        module = getattr(target, "__module__", None)
        if name and module:
            return f"{module}.{name}", target
        raise TargetError(
            f"target is of type {type(target).__name__}, not a module, a function or an ak.Workload"
        )
    module_name, sep, attr = target.partition(":")
    if not module_name or (sep and not attr):
        raise TargetError(f"target {target!r} is malformed; expected 'module' or 'module:function'")
    from approxkit.targets import import_target, is_file_target

    try:
        module = import_target(module_name, target)
    except TargetError:
        if not sep and "." in module_name and not is_file_target(module_name):
            parent, _, leaf = module_name.rpartition(".")  # 'package.module.function' with dots
            try:
                return resolve_target(f"{parent}:{leaf}")
            except TargetError:
                pass
        raise
    if not sep:
        return module.__name__, module
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise TargetError(f"module {module_name!r} has no attribute {attr!r} (target {target!r})")
        obj = getattr(obj, part)
    try:
        return resolve_target(obj)
    except TargetError as exc:
        raise TargetError(f"{exc} (target {target!r})") from None


def sites(target: str | ModuleType | Any) -> list[Site]:
    """Every site of a module (and its submodules), of one function, or of an ak.Workload
    (the sites it names, else those of the module that defines its ``run``), sorted by id."""
    from approxkit.workload import Workload

    prefix, obj = resolve_target(target)
    if isinstance(obj, Workload) and obj.sites is not None:
        return sorted((REGISTRY.get(s) for s in obj.sites), key=lambda s: s.id)
    if isinstance(obj, ModuleType):
        _import_submodules(obj)
    return REGISTRY.under(prefix)


def _import_submodules(module: ModuleType) -> None:
    """Import a package's submodules so that their decorators have registered their sites."""
    path = getattr(module, "__path__", None)
    if not path:
        return
    import pkgutil

    for info in pkgutil.walk_packages(path, module.__name__ + "."):
        if info.name.rsplit(".", 1)[-1].startswith("_") or info.name.endswith("__main__"):
            continue
        try:
            importlib.import_module(info.name)
        except Exception:  # noqa: BLE001 - an optional submodule that cannot import has no sites to list
            continue
