"""Which code produced a result: the one code-version function of the package.

Trial stores (``simulation.runner``), sweep stores (``sweeps.store``) and the report of
``tavc reproduce`` record it, so that a result can be traced to the commit that made it.
"""

from __future__ import annotations

import functools
import importlib.metadata
import subprocess
from pathlib import Path

__all__ = ["code_version", "git_output", "git_revision", "package_version"]


def package_version() -> str:
    """The installed ``tavc-sched`` distribution's version (``"unknown"`` if none).

    Examples
    --------
    >>> isinstance(package_version(), str)
    True
    """
    try:
        return importlib.metadata.version("tavc-sched")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def git_output(*args: str, cwd: Path) -> str:
    """Stripped output of ``git args...`` run in ``cwd`` (``""`` if git fails).

    Examples
    --------
    >>> git_output("--no-such-option", cwd=Path("."))
    ''
    """
    try:
        return subprocess.run(
            ["git", *args], cwd=cwd, capture_output=True, text=True, timeout=5, check=False,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


@functools.cache
def git_revision() -> tuple[str, bool]:
    """The package's git commit and whether tracked files differ from it: ``("", False)``
    outside a checkout.

    The one definition of "uncommitted changes" in the toolkit (trial manifests, sweep
    stores and the report all use it): ``git describe --dirty`` looks at tracked files
    only, so a figure a user wrote into the repository (``tavc gantt ... --out
    idling.png``) does not make the code dirty; an edit to a module does.

    Examples
    --------
    >>> rev, dirty = git_revision()
    >>> isinstance(rev, str) and isinstance(dirty, bool)
    True
    """
    rev = git_output("describe", "--always", "--dirty", "--abbrev=12",
                     cwd=Path(__file__).resolve().parent)
    return rev.removesuffix("-dirty"), rev.endswith("-dirty")


@functools.cache
def code_version() -> str:
    """The package's version plus its git commit (``-dirty`` with uncommitted changes).

    The commit is the package's own directory's, not the working directory's: the
    commit of the code that ran. Asked once per process: the code a process runs is the
    code it loaded (a reproduce run writes some fifty trial manifests, and each ``git``
    call costs about 8 ms). A stale editable install can import the package as a
    namespace (no ``__version__``); the installed distribution's metadata still knows
    the version.

    Examples
    --------
    >>> code_version().split("+")[0] in (package_version(), __import__("tavc_sched").__version__)
    True
    """
    import tavc_sched

    version = getattr(tavc_sched, "__version__", None) or package_version()
    rev, dirty = git_revision()
    return f"{version}+{rev}{'-dirty' if dirty else ''}" if rev else version
