"""The toolkit's JSON: plain types only, and no ``NaN`` (one rule for every ``--json``).

Results give their data with ``to_dict()``; :func:`dumps` writes it, turning numpy
values, fractions and tuples into plain JSON and every non-finite number into ``null``
(JSON has neither NaN nor infinity, and ``NaN`` breaks strict parsers).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

__all__ = ["jsonable", "dumps"]


def jsonable(value: Any) -> Any:
    """``value`` with numpy scalars and arrays, fractions and tuples made plain JSON.

    The one rule for non-finite numbers in ``--json`` output: NaN and infinities become
    ``null`` (JSON has neither, and ``NaN`` breaks strict parsers).

    Examples
    --------
    >>> import numpy as np
    >>> from fractions import Fraction
    >>> jsonable({"a": np.float64("nan"), "b": (Fraction(1, 2), np.int64(3)), 4: float("inf")})
    {'a': None, 'b': [0.5, 3], '4': None}
    """
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int) and not hasattr(value, "item"):
        return value
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars, without importing numpy
        return jsonable(value.tolist())
    if isinstance(value, Fraction):
        value = float(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def dumps(value: Any, **kwargs: Any) -> str:
    """JSON text of ``value`` after :func:`jsonable`; never contains ``NaN``.

    Examples
    --------
    >>> dumps({"x": float("nan"), "y": 0.1 + 0.2})
    '{"x": null, "y": 0.30000000000000004}'
    """
    return json.dumps(jsonable(value), allow_nan=False, **kwargs)
