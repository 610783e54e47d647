"""Argument checks at the boundary of the simulation's public functions.

Like scikit-learn's ``check_scalar``: a wrong type is a ``TypeError`` that says what was
expected and how to fix the call; a wrong value is a ``ModelError``. Nothing is coerced
silently (``trials="3"``, ``trials=2.5``, ``seeds="abc"`` as three seeds).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError

__all__ = ["check_count", "check_seed", "check_seeds", "check_mapping"]


def _is_int(value: Any) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)


def check_count(value: Any, name: str, *, minimum: int = 0) -> int:
    """An integer ``>= minimum`` (``TypeError`` for a float, a string or a bool).

    Examples
    --------
    >>> check_count(3, "trials")
    3
    >>> check_count(2.5, "trials")
    Traceback (most recent call last):
    ...
    TypeError: trials: expected an integer, got float 2.5; pass a whole number such as trials=2
    """
    if not _is_int(value):
        hint = ""
        if isinstance(value, float) or (isinstance(value, str) and value.strip().isdigit()):
            try:
                hint = f"; pass a whole number such as {name}={int(float(value))}"
            except ValueError:
                hint = ""
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__} {value!r}{hint}")
    if value < minimum:
        raise ModelError(f"expected an integer >= {minimum}, got {value}", key=name)
    return int(value)


def check_seed(seed: Any, name: str = "seed") -> Any:
    """A root seed: ``None``, a non-negative integer or a ``numpy.random.SeedSequence``.

    Examples
    --------
    >>> check_seed(7), check_seed(None)
    (7, None)
    >>> check_seed("7")
    Traceback (most recent call last):
    ...
    TypeError: seed: expected None, a non-negative integer or a numpy.random.SeedSequence, got str '7'
    """
    if seed is None or isinstance(seed, np.random.SeedSequence):
        return seed
    if not _is_int(seed):
        raise TypeError(f"{name}: expected None, a non-negative integer or a "
                        f"numpy.random.SeedSequence, got {type(seed).__name__} {seed!r}")
    if seed < 0:
        raise ModelError(f"expected a non-negative integer, got {seed}", key=name)
    return int(seed)


def check_seeds(seeds: Any) -> list[Any]:
    """The per-trial seeds of a backend's ``run_seeds``: a sequence of seeds.

    Examples
    --------
    >>> check_seeds([1, 2])
    [1, 2]
    >>> check_seeds("abc")
    Traceback (most recent call last):
    ...
    TypeError: seeds: expected a list of per-trial seeds (integers or SeedSequences), got str 'abc'; for one trial pass seeds=['abc']
    """
    if isinstance(seeds, str | bytes | Mapping) or not isinstance(seeds, Sequence | np.ndarray):
        raise TypeError(f"seeds: expected a list of per-trial seeds (integers or "
                        f"SeedSequences), got {type(seeds).__name__} {seeds!r}; for one trial "
                        f"pass seeds=[{seeds!r}]")
    out = list(seeds)
    for i, s in enumerate(out):
        if isinstance(s, np.random.Generator):
            raise ModelError("expected an int or SeedSequence seed for a trial (not a Generator)",
                             key=f"seeds[{i}]")
        check_seed(s, f"seeds[{i}]")
    return out


def check_mapping(value: Any, name: str, example: str) -> Mapping[str, Any]:
    """A mapping with string keys (``TypeError`` naming ``example`` otherwise).

    Examples
    --------
    >>> check_mapping(["learner.epsilon"], "overrides", "{'learner.epsilon': 0.2}")
    Traceback (most recent call last):
    ...
    TypeError: overrides: expected a mapping such as {'learner.epsilon': 0.2}, got list ['learner.epsilon']
    """
    if not isinstance(value, Mapping):
        raise TypeError(f"{name}: expected a mapping such as {example}, got "
                        f"{type(value).__name__} {value!r}")
    for key in value:
        if not isinstance(key, str):
            raise TypeError(f"{name}: expected string keys such as {example}, got "
                            f"{type(key).__name__} {key!r}")
    return value


# Field checks of the TOML loaders (scenario, learner spec): the value, or a
# ModelError naming the file and key.


def _is_number(value: Any) -> bool:
    # bool is an int subclass; a TOML `true` is never a speed.
    return isinstance(value, int | float) and not isinstance(value, bool)


def _number(
    value: Any,
    *,
    file: str | None,
    key: str,
    minimum: float | None = None,
    strict: bool = False,
    maximum: float | None = None,
) -> float:
    """A finite float, optionally bounded below (``strict``: exclusive) and above."""
    if not _is_number(value) or not math.isfinite(value):
        raise ModelError(f"expected a finite number, got {value!r}", file=file, key=key)
    value = float(value)
    if minimum is not None:
        if strict and value <= minimum:
            raise ModelError(f"expected a number > {minimum:g}, got {value:g}", file=file, key=key)
        if not strict and value < minimum:
            raise ModelError(f"expected a number >= {minimum:g}, got {value:g}", file=file, key=key)
    if maximum is not None and value > maximum:
        raise ModelError(f"expected a number <= {maximum:g}, got {value:g}", file=file, key=key)
    return value


def _integer(value: Any, *, file: str | None, key: str, minimum: int = 0) -> int:
    if not isinstance(value, int) or isinstance(value, bool):
        raise ModelError(f"expected an integer, got {value!r}", file=file, key=key)
    if value < minimum:
        raise ModelError(f"expected an integer >= {minimum}, got {value}", file=file, key=key)
    return int(value)


def _string(value: Any, *, file: str | None, key: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ModelError(f"expected a non-empty string, got {value!r}", file=file, key=key)
    return value


def _table(value: Any, *, file: str | None, key: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ModelError(f"expected a table, got {type(value).__name__}", file=file, key=key)
    return value


def _check_keys(data: Mapping[str, Any], allowed: Sequence[str] | frozenset, *, file, key) -> None:
    for name in data:
        if name not in allowed:
            where = f"{key}.{name}" if key else str(name)
            raise ModelError(
                f"unknown key; expected one of {', '.join(sorted(allowed))}", file=file, key=where
            )
