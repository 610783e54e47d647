"""matplotlib's pyplot for the toolkit's figures, on a non-interactive backend.

Every module that draws imports pyplot through :func:`pyplot`, so none imports
matplotlib at its top (importing it costs a quarter of a second, which the command
line does not pay unless it draws) and none imports another module only for this.
"""

from __future__ import annotations

from typing import Any

__all__ = ["pyplot", "kept_backend"]


#: Backends drawn on as they are: the file backends, and Jupyter's (a notebook shows the
#: figures inline or as widgets; switching to Agg would hide them for the whole session).
KEPT_BACKENDS = ("agg", "pdf", "svg", "cairo", "ps", "pgf", "nbagg", "widget", "ipympl")


def kept_backend(name: str) -> bool:
    """Whether :func:`pyplot` draws on backend ``name`` without switching to Agg.

    Examples
    --------
    >>> kept_backend("Agg"), kept_backend("module://matplotlib_inline.backend_inline")
    (True, True)
    >>> kept_backend("TkAgg"), kept_backend("QtAgg")
    (False, False)
    """
    b = name.lower()
    return b in KEPT_BACKENDS or b.startswith(("module://matplotlib_inline", "module://ipympl"))


def pyplot() -> Any:
    """``matplotlib.pyplot``, switched to Agg unless a file backend or a notebook's is in
    use (a window backend would open windows from the command line and need a display).

    Examples
    --------
    >>> plt = pyplot()
    >>> kept_backend(plt.get_backend())
    True
    """
    import matplotlib

    if not kept_backend(matplotlib.get_backend()):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
