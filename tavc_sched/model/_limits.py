"""The magnitude limit on every number of a model or schedule (``docs/model-format.md``).

A number is finite and, unless it is zero (where zero is allowed: idle times, class
values, ``not_before``), its magnitude lies in ``[MIN_MAGNITUDE, MAX_MAGNITUDE]``. Why
these bounds: every quantity the toolkit derives is a short product, quotient or sum of
them. A job's time is at most ``work x time <= 1e24``, a reward rate ``w / g`` at most
``1e12 / 1e-24 = 1e36``, and ``Σ w C <= n^2 x 1e36``: far from the float limit
``1.8e308`` for any instance an exact solver can touch. Without the bounds, ``weight =
work = 1e308`` validated and then overflowed into ``inf`` objectives, "deadlocks at time
1e+308" and numpy overflow warnings.

Callers check type, sign and finiteness with their own messages first; this module only
adds the range.
"""

from __future__ import annotations

from tavc_sched._errors import ModelError

#: Largest magnitude of any number in a model or schedule file.
MAX_MAGNITUDE = 1e12
#: Smallest magnitude of a non-zero number (times, speeds and frequencies are divisors).
MIN_MAGNITUDE = 1e-12


def check_magnitude(value: float, key: str, what: str = "number") -> float:
    """Return ``value`` if it is 0 or its magnitude is within the limit, else raise.

    Parameters
    ----------
    value
        A finite float (the caller has checked type, sign and finiteness).
    key
        The dotted key the error names.
    what
        What the number is, for the message.

    Examples
    --------
    >>> check_magnitude(2.0, "jobs[0].work", "work")
    2.0
    >>> check_magnitude(1e308, "jobs[0].work", "work")
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: jobs[0].work: expected a work of magnitude between 1e-12 and 1e+12 (the magnitude limit, docs/model-format.md), got 1e+308
    """
    if value != 0 and not MIN_MAGNITUDE <= abs(value) <= MAX_MAGNITUDE:
        raise ModelError(
            f"expected a {what} of magnitude between {MIN_MAGNITUDE:g} and {MAX_MAGNITUDE:g} "
            f"(the magnitude limit, docs/model-format.md), got {value:g}", key=key)
    return value
