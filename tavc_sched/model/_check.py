"""Argument checks at the boundary of the public API (in the spirit of scikit-learn's
``check_scalar``).

A wrong *type* is a :class:`TypeError` saying what was expected and how to fix the call;
a wrong *value* is a :class:`~tavc_sched._errors.ModelError` (a ``ValueError``) naming the
argument. Nothing is coerced silently: ``time_limit="5"`` and ``node_limit=2.5`` are
refused, not turned into numbers; ``True`` is not an integer here.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from typing import Any

from tavc_sched._errors import ModelError

__all__ = ["check_scalar", "check_bool", "check_index", "check_int_sequence"]


def _kind(target: type) -> str:
    return "an integer" if target is int else "a number"


def check_scalar(
    x: Any,
    name: str,
    target_type: type,
    *,
    min_val: float | None = None,
    max_val: float | None = None,
    include_boundaries: str = "both",
    allow_none: bool = False,
) -> Any:
    """``x`` if it is a finite ``int`` (``target_type=int``) or real number (``float``)
    within the bounds; ``None`` passes when ``allow_none``.

    Parameters
    ----------
    x
        The value to check.
    name
        The argument's name, used in messages.
    target_type
        ``int`` (integers only: numpy integers pass, ``bool`` and ``2.5`` do not) or
        ``float`` (any real number, integers included; never ``bool`` or ``str``).
    min_val, max_val
        Bounds (``None``: unbounded).
    include_boundaries
        ``"both"``, ``"left"``, ``"right"`` or ``"neither"``: which bounds are allowed.
    allow_none
        Whether ``None`` means "not given".

    Examples
    --------
    >>> check_scalar(5, "node_limit", int, min_val=1)
    5
    >>> check_scalar("5", "time_limit", float, min_val=0, include_boundaries="neither")
    Traceback (most recent call last):
    ...
    TypeError: time_limit must be a number, got str '5'; pass a number, e.g. time_limit=5
    >>> check_scalar(2.5, "node_limit", int, min_val=1)
    Traceback (most recent call last):
    ...
    TypeError: node_limit must be an integer, got float 2.5; pass an int, e.g. node_limit=2
    >>> check_scalar(0, "time_limit", float, min_val=0, include_boundaries="neither")
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: time_limit: expected a number > 0, got 0
    """
    if x is None and allow_none:
        return None
    if target_type is int:
        ok = isinstance(x, numbers.Integral) and not isinstance(x, bool)
        example = int(x) if isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x) else 1
        hint = f"pass an int, e.g. {name}={example}"
    elif target_type is float:
        ok = isinstance(x, numbers.Real) and not isinstance(x, bool)
        hint = f"pass a number, e.g. {name}={x}" if isinstance(x, str) and _parses(x) else \
            f"pass a number, e.g. {name}=1.0"
    else:  # pragma: no cover - a programming error in the caller
        raise ValueError(f"target_type must be int or float, got {target_type!r}")
    if not ok:
        what = " or None" if allow_none else ""
        raise TypeError(f"{name} must be {_kind(target_type)}{what}, got "
                        f"{type(x).__name__} {x!r}; {hint}")
    if target_type is float and not math.isfinite(float(x)):
        raise ModelError(f"expected a finite number, got {x!r}", key=name)
    left = include_boundaries in ("both", "left")
    right = include_boundaries in ("both", "right")
    if min_val is not None and (x < min_val or (x == min_val and not left)):
        raise ModelError(f"expected {_kind(target_type)} {'>=' if left else '>'} {min_val:g}, "
                         f"got {x!r}", key=name)
    if max_val is not None and (x > max_val or (x == max_val and not right)):
        raise ModelError(f"expected {_kind(target_type)} {'<=' if right else '<'} {max_val:g}, "
                         f"got {x!r}", key=name)
    return x


def _parses(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def check_bool(x: Any, name: str, *, allow_none: bool = False) -> bool | None:
    """``x`` if it is ``True`` or ``False`` (numpy booleans too); never a truthy string.

    Examples
    --------
    >>> check_bool("no", "allow_idle")
    Traceback (most recent call last):
    ...
    TypeError: allow_idle must be True or False, got str 'no'
    """
    if x is None and allow_none:
        return None
    if isinstance(x, bool) or type(x).__name__ == "bool_":
        return bool(x)
    raise TypeError(f"{name} must be True or False{' or None' if allow_none else ''}, got "
                    f"{type(x).__name__} {x!r}")


def check_index(x: Any, name: str, size: int, what: str,
                names: Sequence[str] | Callable[[], Sequence[str]] | None = None) -> int:
    """An index ``0 <= x < size`` of ``what`` (an ``int``, not a float or a name).

    ``names`` (or a function returning them, called only for the message: hot paths
    check indices on every call) lists what the indices stand for.

    Examples
    --------
    >>> check_index(5, "k", 2, "class", ["k1", "k2"])
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: k: expected a class index 0..1 (k1, k2), got 5
    """
    if type(x) is int and 0 <= x < size:  # the common case, cheaply (hot paths)
        return x
    if isinstance(x, bool) or not isinstance(x, numbers.Integral):
        hint = f"; use the index of {x!r}, e.g. problem.index({what!r}, {x!r})" if isinstance(x, str) else ""
        raise TypeError(f"{name} must be an integer {what} index, got {type(x).__name__} {x!r}{hint}")
    if not 0 <= x < size:
        if callable(names):
            names = names()
        listed = f" ({', '.join(names)})" if names else ""
        raise ModelError(f"expected a {what} index 0..{size - 1}{listed}, got {x}", key=name)
    return int(x)


def check_int_sequence(x: Any, name: str, length: int, *, what: str = "entry") -> tuple[int, ...]:
    """A sequence of ``length`` integers (counts, profiles), as a tuple.

    Examples
    --------
    >>> check_int_sequence((3, 3), "counts", 2)
    (3, 3)
    >>> check_int_sequence((3, 3, 0), "counts", 2, what="class")
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: counts: expected 2 entries (one per class), got 3
    """
    if isinstance(x, str | bytes) or not isinstance(x, Sequence | _array_type()):
        raise TypeError(f"{name} must be a sequence of {length} integers, got {type(x).__name__} {x!r}")
    values = list(x)
    if len(values) != length:
        raise ModelError(f"expected {length} entries (one per {what}), got {len(values)}", key=name)
    for idx, v in enumerate(values):
        check_scalar(v, f"{name}[{idx}]", int)
    return tuple(int(v) for v in values)


def _array_type() -> type:
    import numpy as np

    return np.ndarray
