"""Digests of trial logs from their raw values, table by table, for pinned-result tests.

A pin must fail only when a result changes, and then say where: each table is hashed
from its columns' raw values (IEEE-754 bytes of float columns, 64-bit integers, the text
of string columns), not from pandas' CSV or dtype text, which a pandas release may
change without any result changing; and each table has its own digest, so a failure
names the tables that differ. The end state and the meta are hashed as sorted JSON
(Python's float repr, which round-trips).
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np
import pandas as pd

#: The tables of a TrialLog, then its two mappings.
PARTS = ("robots", "visits", "traversals", "q_snapshots", "events", "end_state", "meta")


def _column(values: pd.Series) -> bytes:
    array = values.to_numpy()
    kind = array.dtype.kind
    if kind == "f":
        return b"f8" + np.ascontiguousarray(array, dtype="<f8").tobytes()
    if kind in "iub":
        return b"i8" + np.ascontiguousarray(array, dtype="<i8").tobytes()
    text = "\x1f".join("\x00" if v is None or (isinstance(v, float) and math.isnan(v))
                       else str(v) for v in array)
    return b"tx" + text.encode()


def table_digest(frame: pd.DataFrame) -> str:
    """First 16 hex digits of SHA-256 over the table's column names and raw values."""
    h = hashlib.sha256(str(len(frame)).encode())
    for name in frame.columns:
        h.update(b"\x1d" + str(name).encode() + b"\x1e" + _column(frame[name]))
    return h.hexdigest()[:16]


def _mapping_digest(mapping: Any) -> str:
    return hashlib.sha256(json.dumps(mapping, sort_keys=True, default=repr).encode()
                          ).hexdigest()[:16]


def log_digests(log: Any) -> dict[str, str]:
    """``part -> digest`` for every part of :data:`PARTS`.

    Examples
    --------
    >>> from tavc_sched.simulation.trial.log import TrialLog
    >>> sorted(log_digests(TrialLog.empty())) == sorted(PARTS)
    True
    """
    out = {name: table_digest(getattr(log, name)) for name in PARTS[:5]}
    out.update(end_state=_mapping_digest(log.end_state), meta=_mapping_digest(log.meta))
    return out


def changed(got: dict[str, str], want: dict[str, str]) -> list[str]:
    """The parts whose digests differ (for a readable failure)."""
    return [p for p in PARTS if got.get(p) != want.get(p)]
