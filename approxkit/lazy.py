"""Lazy package exports (PEP 562): a package's public names are imported when first used.

A package lists its exports once, as ordinary imports under ``if TYPE_CHECKING:`` (so type
checkers, editors and readers see them), and then calls ``lazy_exports``::

    from typing import TYPE_CHECKING
    from approxkit.lazy import lazy_exports

    if TYPE_CHECKING:
        from approxkit.config import Config
    __all__ = ["Config"]
    lazy_exports(__name__, __file__)

At run time those imports are not executed: the first ``pkg.Config`` (or ``from pkg import
Config``) reads them from the package's source and imports ``approxkit.config``, and the value
is then a plain module attribute. So ``import approxkit`` or ``import robotics`` costs almost
nothing, and a program (the CLI's ``--help``, a pytest session) loads only what it touches.

An export may share its name with the submodule defining it (``approxkit.sites`` is both the
module and the function ``sites`` in it). Importing such a submodule makes Python set the
package attribute to the module; the package keeps the exported function instead, exactly as
an eager ``from approxkit.sites import sites`` in ``__init__`` would.
"""

from __future__ import annotations

import importlib
import sys
from types import ModuleType

Origins = dict[str, tuple[str, str]]  # exported name -> (module, attribute in it)


class _LazyPackage(ModuleType):
    """A package whose exports are imported on first use (see `lazy_exports`)."""

    def __setattr__(self, name: str, value: object) -> None:
        if isinstance(value, ModuleType) and value.__name__ == f"{self.__name__}.{name}":
            origin = _origins(self).get(name)
            if origin is not None and origin[0] == value.__name__ and hasattr(value, origin[1]):
                value = getattr(value, origin[1])  # the export, not its submodule
        super().__setattr__(name, value)


def lazy_exports(package: str, init_file: str) -> None:
    """Make the imports under ``if TYPE_CHECKING:`` in ``init_file`` the lazy exports of the
    (already imported, executing) package ``package``."""
    module = sys.modules[package]
    module.__dict__["__lazy_source__"] = init_file
    module.__dict__["__getattr__"] = lambda name: _resolve(module, name)
    module.__dict__["__dir__"] = lambda: sorted({*module.__dict__, *_origins(module)})
    module.__class__ = _LazyPackage


def _resolve(module: ModuleType, name: str) -> object:
    origin = _origins(module).get(name)
    if origin is None:
        raise AttributeError(f"module {module.__name__!r} has no attribute {name!r}")
    source, attribute = origin
    if source == module.__name__:  # ``from pkg import submodule`` in pkg itself
        value: object = importlib.import_module(f"{source}.{attribute}")
    else:
        try:
            value = getattr(importlib.import_module(source), attribute)
        except AttributeError:  # a submodule its package does not import itself
            value = importlib.import_module(f"{source}.{attribute}")
    module.__dict__[name] = value
    return value


def _origins(module: ModuleType) -> Origins:
    """The exports of a lazy package, read from its source once (on the first lookup)."""
    cached: Origins | None = module.__dict__.get("__lazy_origins__")
    if cached is None:
        with open(module.__dict__["__lazy_source__"], encoding="utf-8") as file:
            source = file.read()
        cached = module.__dict__["__lazy_origins__"] = _type_checking_imports(source)
    return cached


def _type_checking_imports(source: str) -> Origins:
    """``name -> (module, attribute)`` for every absolute ``from M import a as b`` under
    ``if TYPE_CHECKING:`` at the top level of ``source``."""
    import ast

    origins: Origins = {}
    for node in ast.parse(source).body:
        if not (isinstance(node, ast.If) and isinstance(node.test, ast.Name)
                and node.test.id == "TYPE_CHECKING"):
            continue
        for statement in node.body:
            if isinstance(statement, ast.ImportFrom) and statement.module and not statement.level:
                for alias in statement.names:
                    origins[alias.asname or alias.name] = (statement.module, alias.name)
    return origins
