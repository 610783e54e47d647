"""The module paths simulation had before its split into subpackages (issue 19).

Scripts import ``tavc_sched.simulation.engine``, ``...runner``, ``...spatial.kernel``
and the like; those paths stay importable and give the very module object of the new
layout (so ``monkeypatch`` and private names work as before). A meta-path finder maps
each old name to its new one; nothing is imported until asked for.

Examples
--------
>>> import importlib
>>> old = importlib.import_module("tavc_sched.simulation.runner")
>>> old is importlib.import_module("tavc_sched.simulation.batch.runner")
True
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
from types import ModuleType
from typing import Any

_BASE = "tavc_sched.simulation"

#: Old module (under ``tavc_sched.simulation``) -> its module in the new layout; an old
#: package maps its submodules too (``spatial.kernel`` -> ``backends.spatial.kernel``).
MOVED = {
    "engine": "backends.queueing.engine",
    "engine_kernel": "backends.queueing.kernel",
    "spatial": "backends.spatial",
    "core": "trial.core",
    "log": "trial.log",
    "mva": "theory.mva",
    "queueing_model": "theory.queueing_model",
    "metrics": "analysis.metrics",
    "stats": "analysis.stats",
    "policies": "analysis.policies",
    "convergence": "analysis.convergence",
    "_state_kernel": "analysis._state_kernel",
    "experiment_spec": "experiments.spec",
    "curves": "experiments.curves",
    "runner": "batch.runner",
    "_interrupt": "batch._interrupt",
}


def new_name(name: str) -> str | None:
    """The new module path of old module path ``name``, or ``None`` if it did not move.

    Examples
    --------
    >>> new_name("tavc_sched.simulation.spatial.kernel")
    'tavc_sched.simulation.backends.spatial.kernel'
    >>> new_name("tavc_sched.simulation.scenario") is None
    True
    """
    prefix = _BASE + "."
    if not name.startswith(prefix):
        return None
    head, _, rest = name[len(prefix):].partition(".")
    if head not in MOVED:
        return None
    return f"{prefix}{MOVED[head]}" + (f".{rest}" if rest else "")


class _Alias(importlib.abc.Loader):
    def __init__(self, target: str) -> None:
        self.target = target

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        return importlib.import_module(self.target)

    def exec_module(self, module: ModuleType) -> None:
        pass  # the module object is the new one, already executed


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, name: str, path: object = None, target: object = None):
        new = new_name(name)
        if new is None:
            return None
        return importlib.util.spec_from_loader(name, _Alias(new))


def names_of(package: str, module: str) -> Any:
    """A package ``__getattr__`` that serves every name of its submodule ``module`` (an
    old module that became a package keeps offering its names, loaded on first use).

    Examples
    --------
    >>> get = names_of("tavc_sched.simulation.trial", "rules")
    >>> get("trial_streams").__name__
    'trial_streams'
    """

    def __getattr__(name: str) -> Any:
        target = importlib.import_module(f"{package}.{module}")
        try:
            return getattr(target, name)
        except AttributeError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None

    return __getattr__


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())
