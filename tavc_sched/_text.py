"""Text for people, written once: counts with their noun in the right number, titles.

Every count the command line prints (``1 node``, ``2 nodes``, ``1 worker``) goes through
:func:`plural`, so no output reads "1 nodes"; a title with its paper reference goes
through :func:`titled`, so none reads "My study ()". It lives below the command line
because library reports (:func:`tavc_sched.games.analysis.format_report`, the equilibria
text) print counts too. It imports nothing.
"""

from __future__ import annotations

__all__ = ["plural", "titled"]

#: Nouns whose plural is not the noun plus ``s`` or ``es``.
_IRREGULAR = {"child": "children", "erratum": "errata", "analysis": "analyses"}


def plural(count: int | float, word: str, many: str | None = None, *,
           thousands: bool = False) -> str:
    """``count`` and ``word``, in the singular for exactly one and the plural otherwise.

    Parameters
    ----------
    count
        The number (``1`` and ``1.0`` take the singular, ``0`` the plural, as English).
    word
        The noun in the singular; a phrase (``"seed set"``, ``"frozen twin"``) inflects
        its last word.
    many
        The plural when it is not regular (default: ``+es`` after s, x, z, ch and sh,
        ``+s`` otherwise).
    thousands
        Group the digits (``100,000 points``).

    Returns
    -------
    str
        ``"1 node"``, ``"2 nodes"``.

    Examples
    --------
    >>> plural(1, "node"), plural(0, "node"), plural(2, "class"), plural(3, "seed set")
    ('1 node', '0 nodes', '2 classes', '3 seed sets')
    >>> plural(1, "trial per point", "trials per point"), plural(100000, "point", thousands=True)
    ('1 trial per point', '100,000 points')
    """
    if many is None:
        head, _, last = word.rpartition(" ")
        if last in _IRREGULAR:
            many_last = _IRREGULAR[last]
        elif last.endswith(("s", "x", "z", "ch", "sh")):
            many_last = last + "es"
        else:
            many_last = last + "s"
        many = f"{head} {many_last}" if head else many_last
    shown = f"{count:,}" if thousands else f"{count:g}" if isinstance(count, float) else str(count)
    return f"{shown} {word if count == 1 else many}"


def titled(title: str, reference: str | None) -> str:
    """``title (reference)``, or ``title`` alone when the reference is empty or missing.

    Experiment files name the paper's table or figure an experiment reproduces
    (``paper = "Table 1, Figs. 4-5"``); one of your own has none.

    Examples
    --------
    >>> titled("Base distribution", "Table 1"), titled("My study", ""), titled("X", "  ")
    ('Base distribution (Table 1)', 'My study', 'X')
    """
    reference = (reference or "").strip()
    return f"{title} ({reference})" if reference else title
