"""matplotlib's pyplot for the toolkit's figures, on a non-interactive backend.

Every module that draws imports pyplot through :func:`pyplot`, so none imports
matplotlib at its top (importing it costs a quarter of a second, which the command
line does not pay unless it draws) and none imports another module only for this.
"""

from __future__ import annotations

from typing import Any

__all__ = ["pyplot"]


def pyplot() -> Any:
    """``matplotlib.pyplot``, switched to Agg unless a file backend is already chosen.

    Examples
    --------
    >>> plt = pyplot()
    >>> plt.get_backend().lower() in ("agg", "pdf", "svg", "cairo")
    True
    """
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "cairo"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
