"""Finding the user's code a CLI target names: a module, like ``python -m`` finds it, or a file.

``kmeans`` and ``kmeans:workload`` are imported with the current folder on the path (as
``python -m kmeans`` would); ``./kmeans.py`` and ``./kmeans.py:workload`` name a file, imported
under its module name (its dotted name when the file lies in a package). Any exception while
importing becomes a `TargetError` naming the module and the exception (a syntax error: file
and line), so the CLI prints one line and exits 2 instead of a traceback.
"""

from __future__ import annotations

import importlib
import os
import sys
import traceback
from pathlib import Path
from types import ModuleType

from approxkit.errors import TargetError


def is_file_target(module_part: str) -> bool:
    """True when the module part of a target is a file path (``./kmeans.py``, ``a/b.py``)."""
    return module_part.endswith(".py") or "/" in module_part or os.sep in module_part


def import_target(module_part: str, target: str) -> ModuleType:
    """The module a target names: a dotted module name (current folder on the path) or a
    ``.py`` file. Raises `TargetError` naming the module and what went wrong."""
    if is_file_target(module_part):
        name = _file_module(module_part, target)
    else:
        name = module_part
        _put_first_on_path(os.getcwd())
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name is not None and (name == exc.name or name.startswith(exc.name + ".")):
            raise TargetError(
                f"cannot import module {name!r} of target {target!r}: no such module "
                f"(looked in the current folder {os.getcwd()!r} and the installed packages)"
            ) from None
        raise TargetError(f"cannot import module {name!r} of target {target!r}: {_describe(exc)}") from None
    except Exception as exc:  # noqa: BLE001 - the user's module failed while importing: exit 2, one line
        raise TargetError(f"cannot import module {name!r} of target {target!r}: {_describe(exc)}") from None


def _file_module(path_text: str, target: str) -> str:
    """Put the folder that holds a file (or its top package) on the path; its module name."""
    path = Path(path_text).expanduser()
    if not path.is_file():
        what = "is a directory" if path.is_dir() else "does not exist"
        raise TargetError(f"file {path_text!r} of target {target!r} {what}; expected a .py file")
    if path.suffix != ".py":
        raise TargetError(f"file {path_text!r} of target {target!r} is not a .py file")
    path = path.resolve()
    parts = [path.stem]
    folder = path.parent
    while (folder / "__init__.py").is_file() and folder.name.isidentifier():
        parts.insert(0, folder.name)
        folder = folder.parent
    if not all(p.isidentifier() for p in parts):
        raise TargetError(
            f"file {path_text!r} of target {target!r} has no importable module name "
            f"({'.'.join(parts)!r}); rename it to a Python identifier"
        )
    _put_first_on_path(str(folder))
    name = ".".join(parts)
    loaded = sys.modules.get(name)
    if loaded is not None and getattr(loaded, "__file__", None) and Path(loaded.__file__ or "").resolve() != path:
        raise TargetError(
            f"file {path_text!r} of target {target!r} would be module {name!r}, but that name is "
            f"already {loaded.__file__!r}; rename the file"
        )
    return name


def _put_first_on_path(folder: str) -> None:
    if folder not in sys.path and not (folder == os.getcwd() and "" in sys.path):
        sys.path.insert(0, folder)


def _describe(exc: BaseException) -> str:
    """``Type: message`` plus where it happened: a syntax error's file and line, else the
    innermost frame of the traceback."""
    if isinstance(exc, SyntaxError):
        where = f" at {_relative(exc.filename)}:{exc.lineno}" if exc.filename else ""
        return f"{type(exc).__name__}: {exc.msg}{where}"
    lines = str(exc).strip().splitlines()
    text = f"{type(exc).__name__}: {lines[0] if lines else ''}".rstrip(": ")
    frames = traceback.extract_tb(exc.__traceback__)
    user = [f for f in frames if "importlib" not in f.filename and "<frozen" not in f.filename]
    if user:
        text += f" (at {_relative(user[-1].filename)}:{user[-1].lineno})"
    return text


def _relative(filename: str) -> str:
    try:
        rel = os.path.relpath(filename)
    except ValueError:
        return filename
    return filename if rel.startswith("..") else rel
