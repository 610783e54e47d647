"""What the API reference documents: the public modules of the five packages and the
names each exports, and where mkdocstrings finds each name.

Shared by ``gen_pages.py`` (which writes the pages) and ``check_site.py`` (which checks
that the built site has every name); it imports the toolkit, nothing of MkDocs.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import sys
import warnings

#: The documented packages; ``envs`` needs the ``rl`` extra (PettingZoo), which the
#: documentation build installs (.ci/run), and is left out where it is missing.
PACKAGES = ("model", "scheduling", "games", "simulation", "sweeps") + (
    ("envs",) if importlib.util.find_spec("pettingzoo") is not None else ())


def public_modules(package: str) -> list[str]:
    """``tavc_sched.<package>`` and its submodules without a private part, in order.

    The old module paths the simulation keeps as aliases (``simulation._aliases``) are
    not modules of their own and are left out.
    """
    pkg = importlib.import_module(f"tavc_sched.{package}")
    names = [pkg.__name__]
    with warnings.catch_warnings():  # importing a deprecated module path warns
        warnings.simplefilter("ignore", DeprecationWarning)
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if any(part.startswith("_") for part in info.name.split(".")):
                continue
            if info.name.endswith(".gambit_backend"):  # needs pygambit (an optional extra)
                continue
            if importlib.import_module(info.name).__name__ == info.name:
                names.append(info.name)
    return names


def api_members(module_name: str) -> list[str] | None:
    """The names a module exports (``__all__``); ``None`` if it states none."""
    module = importlib.import_module(module_name)
    exported = getattr(module, "__all__", None)
    return None if exported is None else list(exported)


def lazy_members(module_name: str) -> list[str]:
    """The exported names the module serves through its ``__getattr__`` (griffe reads
    source and cannot follow them), not from its own namespace."""
    module = importlib.import_module(module_name)
    return [n for n in api_members(module_name) or () if n not in vars(module)]


def target(module_name: str, name: str) -> str:
    """Where mkdocstrings finds ``module.name``: a lazily exported name (see
    :func:`lazy_members`) by the module holding it."""
    if name not in lazy_members(module_name):
        return f"{module_name}.{name}"
    obj = getattr(importlib.import_module(module_name), name)
    home = getattr(obj, "__module__", None)
    if isinstance(home, str) and home.startswith("tavc_sched") and hasattr(obj, "__qualname__"):
        return f"{home}.{name}"
    for other in sorted(sys.modules):  # a constant: the submodule whose name holds it
        if other.startswith(module_name + ".") and vars(sys.modules[other]).get(name) is obj:
            return f"{other}.{name}"
    raise SystemExit(f"{module_name}.{name}: cannot find where it is defined")


def exported_names() -> dict[str, str]:
    """Every name of every public module's ``__all__`` -> the identifier documenting it
    (``module.name``, or the defining module's for a lazily exported name)."""
    return {f"{module}.{name}": target(module, name)
            for package in PACKAGES for module in public_modules(package)
            for name in api_members(module) or ()}
