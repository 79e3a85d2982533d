"""Finding the workload a CLI or a worker process names as ``module:attribute`` (or
``./file.py:attribute``; see `approxkit.targets`)."""

from __future__ import annotations

from approxkit.errors import TargetError
from approxkit.targets import import_target
from approxkit.workload import Workload


def load_workload(ref: str) -> Workload:
    """The `Workload` named ``module:attribute``; a `TargetError` says what is wrong."""
    module_name, sep, attr = ref.partition(":")
    if not sep or not module_name or not attr:
        example = f"{module_name or 'module'}:{attr or 'workload'}"
        raise TargetError(
            f"workload {ref!r} is malformed; expected 'module:attribute' naming an ak.Workload, "
            f"e.g. {example!r}"
        )
    module = import_target(module_name, ref)
    obj: object = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise TargetError(f"module {module_name!r} has no attribute {attr!r} (workload {ref!r})")
        obj = getattr(obj, part)
    if not isinstance(obj, Workload):
        raise TargetError(
            f"{ref!r} is a {type(obj).__name__}, not an approxkit Workload; "
            "allowed: 'module:attribute' naming an ak.Workload"
        )
    return obj
