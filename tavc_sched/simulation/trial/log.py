"""The trial log: what one simulated trial did, as tidy tables, shared by both backends.

A :class:`TrialLog` holds five DataFrames (``robots``, ``visits``, ``traversals``,
``q_snapshots``, ``events``), the JSON-able ``end_state`` from which another trial can
continue, and ``meta`` (scenario name, backend, seed, hours, circuit names and values,
learner kind). ``save(dir)`` writes one Arrow IPC file per table (``<table>.arrow``,
Feather v2, LZ4-compressed: ``pandas.read_feather`` reads it) plus ``end_state.json`` and
``meta.json`` into a temporary sibling directory and moves it into place with
``os.replace``, so a reader never sees a half-written log. ``load`` also reads the
Parquet tables (``<table>.parquet``) that earlier versions wrote, so their stores resume.

Why Arrow IPC: a trial is written once and read by this toolkit, thousands of times per
``tavc reproduce``; Parquet's encoding made saving and loading 2.6-2.9 times slower
(a 10-h base trial: 18 ms against 7 ms to save, 31 ms against 12 ms to load;
``benchmarks/bench_trial_store.py``), three times as long as simulating the trial.

Columns (``COLUMNS``):

* ``robots``: robot (int id), name, speed (m/s), group (str or None), added_s,
  removed_s (NaN if never removed), start_circuit (circuit of the robot's last target
  when it joined: the sink it stood at, or for a continued trial its last visit).
* ``visits``: time_s, robot, circuit, target (``"source"`` or ``"sink"``); logged when a
  pick-up or delivery completes.
* ``traversals``: robot, circuit, start_s, end_s, duration_s, reward (``value /
  duration_s``, unscaled, per second), value (the circuit's value at ``end_s``).
* ``q_snapshots``: time_s, robot, state (-1 = initial state), action, q (scaled units).
* ``events``: time_s, kind, robot (-1 if none), detail.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError
from tavc_sched._io import writing

__all__ = ["TrialLog", "COLUMNS", "frame"]

#: Column name -> dtype of every table of a trial log.
COLUMNS: dict[str, dict[str, str]] = {
    "robots": {
        "robot": "int64",
        "name": "object",
        "speed": "float64",
        "group": "object",
        "added_s": "float64",
        "removed_s": "float64",
        "start_circuit": "int64",
    },
    "visits": {"time_s": "float64", "robot": "int64", "circuit": "int64", "target": "object"},
    "traversals": {
        "robot": "int64",
        "circuit": "int64",
        "start_s": "float64",
        "end_s": "float64",
        "duration_s": "float64",
        "reward": "float64",
        "value": "float64",
    },
    "q_snapshots": {
        "time_s": "float64",
        "robot": "int64",
        "state": "int64",
        "action": "int64",
        "q": "float64",
    },
    "events": {"time_s": "float64", "kind": "object", "robot": "int64", "detail": "object"},
}

_TABLES = tuple(COLUMNS)

#: File suffix of a stored table (Arrow IPC, Feather v2).
_SUFFIX = ".arrow"


def frame(table: str, rows: Any) -> pd.DataFrame:
    """A DataFrame of ``table`` from row tuples (or column lists), with the fixed dtypes.

    Examples
    --------
    >>> frame("visits", [(1.5, 0, 1, "sink")]).dtypes["robot"].name
    'int64'
    >>> len(frame("events", []))
    0
    """
    cols = COLUMNS[table]
    if not isinstance(rows, Mapping):
        # Column-wise construction: much faster than from_records for long logs.
        rows = list(rows)
        columns = list(zip(*rows, strict=True)) if rows else [()] * len(cols)
        rows = dict(zip(cols, columns, strict=True))
    data = {
        c: np.asarray(rows[c], dtype=object if t == "object" else t) for c, t in cols.items()
    }
    return _normalise(pd.DataFrame(data, copy=False), table)


def _normalise(df: pd.DataFrame, table: str) -> pd.DataFrame:
    """Fixed dtypes; missing text is ``None`` (pandas and Parquet would give NaN)."""
    df = df.astype(COLUMNS[table])
    for col, dtype in COLUMNS[table].items():
        if dtype == "object":
            values = df[col].astype(object)
            missing = values.isna()
            df[col] = values.where(~missing, None) if missing.any() else values
    return df


def _json_default(obj: Any) -> Any:
    # numpy scalars and arrays sneak into end states; JSON wants plain values.
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")


def _until(frame: pd.DataFrame, column: str, end: float) -> pd.DataFrame:
    """The rows with ``column <= end``: a slice when the column is sorted (a trial's
    tables are written in time order), a mask otherwise."""
    values = frame[column].to_numpy(float)
    if len(values) < 2 or (np.diff(values) >= 0).all():
        return frame.iloc[: int(np.searchsorted(values, end, side="right"))].reset_index(drop=True)
    return frame[values <= end].reset_index(drop=True)


@dataclass
class TrialLog:
    """One trial: tables (see the module docstring), ``end_state`` and ``meta``.

    Examples
    --------
    >>> import tempfile, os
    >>> log = TrialLog.empty(meta={"backend": "queueing"})
    >>> d = os.path.join(tempfile.mkdtemp(), "trial")
    >>> log.save(d)
    >>> TrialLog.load(d).meta["backend"]
    'queueing'
    """

    robots: pd.DataFrame
    visits: pd.DataFrame
    traversals: pd.DataFrame
    q_snapshots: pd.DataFrame
    events: pd.DataFrame
    end_state: dict[str, Any] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in _TABLES:
            df = getattr(self, name)
            if not isinstance(df, pd.DataFrame):
                raise ModelError(f"expected a DataFrame, got {type(df).__name__}", key=name)
            missing = [c for c in COLUMNS[name] if c not in df.columns]
            if missing:
                raise ModelError(f"missing columns {missing}", key=name)

    @classmethod
    def empty(cls, *, end_state: dict[str, Any] | None = None, meta: dict[str, Any] | None = None) -> TrialLog:
        """A log with no rows (useful for tests and placeholders)."""
        return cls(
            *(frame(t, []) for t in _TABLES), end_state=dict(end_state or {}), meta=dict(meta or {})
        )

    def truncated(self, hours: float) -> TrialLog:
        """The first ``hours`` of this trial, as a log of a trial that long.

        Everything after ``hours`` is dropped: visits, traversals and events after it,
        Q snapshots after it, robots added after it; a robot removed after it is still
        present. A trial's first hours do not depend on how long it runs (the queueing
        engine draws its random numbers as events happen: tested), so this is the log a
        run of ``hours`` would have written, except that it has no ``end_state`` to
        continue from (``meta["truncated_from_hours"]`` says so).

        Examples
        --------
        >>> log = TrialLog.empty(meta={"hours": 10.0})
        >>> log.truncated(2.5).meta
        {'hours': 2.5, 'truncated_from_hours': 10.0}
        """
        end = float(hours) * 3600.0
        if not (np.isfinite(end) and end >= 0.0):
            raise ModelError(f"expected a non-negative number of hours, got {hours!r}", key="hours")
        robots = self.robots[self.robots["added_s"] <= end].copy()
        robots.loc[robots["removed_s"] > end, "removed_s"] = np.nan
        meta = {**self.meta, "hours": float(hours),
                "truncated_from_hours": self.meta.get("truncated_from_hours",
                                                      self.meta.get("hours"))}
        return TrialLog(
            robots=robots.reset_index(drop=True),
            visits=_until(self.visits, "time_s", end),
            traversals=_until(self.traversals, "end_s", end),
            q_snapshots=_until(self.q_snapshots, "time_s", end),
            events=_until(self.events, "time_s", end),
            end_state={}, meta=meta)

    def save(self, directory: str | os.PathLike[str], *, replace: bool = True) -> None:
        """Write the log to ``directory`` atomically.

        An existing log there is replaced, or with ``replace=False`` kept (this copy is
        dropped): what the trial runner does, so that two processes saving the same trial
        at once (two runs sharing a store) leave one whole copy in place all along. The
        temporary directory is named ``.<name>.<pid>.*`` (:func:`temporary_owner`), so a
        run cleaning up after a killed one leaves another live process's alone.
        """
        target = Path(directory)
        with writing(target):
            target.parent.mkdir(parents=True, exist_ok=True)
            if not replace and target.is_dir():
                return
            self._save(target, replace)

    def _save(self, target: Path, replace: bool) -> None:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.{os.getpid()}.", dir=target.parent))
        try:
            import pyarrow.feather as feather

            for name in _TABLES:
                # LZ4: half the bytes of an uncompressed file (a reproduce stores 1 GB
                # instead of 2) for about 1 ms per 100-h trial.
                feather.write_feather(_to_arrow(getattr(self, name), name),
                                      tmp / f"{name}{_SUFFIX}", compression="lz4")
            for name in ("end_state", "meta"):
                with open(tmp / f"{name}.json", "w", encoding="utf-8") as fh:
                    # Compact: json's C encoder (an indent takes the pure Python one).
                    json.dump(getattr(self, name), fh, default=_json_default,
                              separators=(",", ":"))
            if replace and target.exists():
                # os.replace cannot overwrite a non-empty directory: move the old one
                # aside first, so there is never a moment with a partial log at target.
                old = Path(tempfile.mkdtemp(prefix=f".{target.name}.{os.getpid()}.old.",
                                            dir=target.parent))
                os.replace(target, old / "log")
                _move_in(tmp, target)
                shutil.rmtree(old, ignore_errors=True)
            else:
                _move_in(tmp, target)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> TrialLog:
        """Read a log written by :meth:`save`."""
        src = Path(directory)
        if not src.is_dir():
            raise ModelError("no trial log here (expected a directory)", file=str(src))
        tables = {name: _read_table(src, name) for name in _TABLES}
        extra = {}
        for name in ("end_state", "meta"):
            path = src / f"{name}.json"
            with open(path, encoding="utf-8") as fh:
                try:
                    extra[name] = json.load(fh)
                except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError
                    raise _unreadable(path, src, exc) from None
        return cls(**tables, **extra)


def _move_in(tmp: Path, target: Path) -> None:
    """Rename the finished ``tmp`` to ``target``; if another process has just put a log
    there (the same trial, saved by a run sharing the store), keep that one."""
    try:
        os.replace(tmp, target)
    except OSError:
        if not target.is_dir():
            raise
        shutil.rmtree(tmp, ignore_errors=True)


def temporary_owner(path: Path) -> int | None:
    """The process id in the name of a temporary trial directory (``None``: none).

    Examples
    --------
    >>> temporary_owner(Path(".trial_0003.4242.k2x9")), temporary_owner(Path(".trial_0003.k2x9"))
    (4242, None)
    """
    parts = path.name.split(".")
    return int(parts[2]) if len(parts) > 3 and parts[2].isdigit() else None


def _to_arrow(df: pd.DataFrame, table: str) -> Any:
    """``df`` as an Arrow table of ``table``'s columns, text dictionary-encoded.

    A long text column of few distinct values (visits' ``target``) is then written as
    small integer codes and read back without building a ``str`` per row.
    """
    import pyarrow as pa

    arrays = []
    extra = [c for c in df.columns if c not in COLUMNS[table]]
    for col, dtype in [*COLUMNS[table].items(), *((c, None) for c in extra)]:
        values = df[col].to_numpy()
        if dtype is None:  # a column a caller added: kept, typed by Arrow
            arrays.append(pa.array(values, from_pandas=True))
        elif dtype == "object":
            # pandas' hash table codes text twice as fast as Arrow's dictionary_encode,
            # in the same order (first appearance); missing text is a null code.
            codes, uniques = pd.factorize(values)
            arrays.append(pa.DictionaryArray.from_arrays(
                pa.array(codes.astype(np.int32), mask=codes < 0),
                pa.array(uniques, type=pa.string(), from_pandas=True)))
        else:
            arrays.append(pa.array(np.asarray(values, dtype=dtype)))
    return pa.Table.from_arrays(arrays, names=[*COLUMNS[table], *extra])


def _text(column: Any) -> np.ndarray:
    """An Arrow text column (dictionary-encoded or plain) as an object array, null None."""
    import pyarrow as pa

    array = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    if isinstance(array, pa.DictionaryArray):
        values = np.array([*array.dictionary.to_pylist(), None], dtype=object)
        return values[array.indices.fill_null(len(values) - 1).to_numpy(zero_copy_only=False)]
    return np.array(array.to_pylist(), dtype=object)


def _require_columns(names: Sequence[str], table: str, path: Path) -> None:
    missing = [c for c in COLUMNS[table] if c not in names]
    if missing:
        raise ModelError(f"missing columns {missing}", file=str(path))


def _from_arrow(arrow: Any, table: str, path: Path) -> pd.DataFrame:
    _require_columns(arrow.column_names, table, path)
    data = {}
    for col, dtype in COLUMNS[table].items():
        column = arrow.column(col)
        # A copy: Arrow's buffers are read-only, and a loaded log is the caller's to edit.
        values = (_text(column) if dtype == "object"
                  else np.array(column.to_numpy(), dtype=dtype))
        # An explicit dtype: pandas 3 would read an object array of text as ``str``.
        data[col] = pd.Series(values, dtype=dtype, copy=False)
    for col in arrow.column_names:
        if col not in COLUMNS[table]:  # a column a caller added
            data[col] = arrow.column(col).to_pandas()
    return pd.DataFrame(data, copy=False)


def _read_table(src: Path, table: str) -> pd.DataFrame:
    """Table ``table`` of the trial in ``src``: its Arrow file, or an earlier version's
    Parquet file."""
    import pyarrow.feather as feather

    path = src / f"{table}{_SUFFIX}"
    legacy = src / f"{table}.parquet"
    if not path.is_file() and legacy.is_file():
        try:
            df = pd.read_parquet(legacy)
        except (OSError, ValueError) as exc:  # pyarrow's ArrowInvalid is a ValueError
            raise _unreadable(legacy, src, exc) from None
        _require_columns(list(df.columns), table, legacy)
        return _normalise(df, table)
    if not path.is_file():
        raise ModelError("missing table of a trial log", file=str(path))
    try:
        arrow = feather.read_table(path, memory_map=False)
    except (OSError, ValueError) as exc:  # pyarrow's ArrowInvalid is a ValueError
        raise _unreadable(path, src, exc) from None
    return _from_arrow(arrow, table, path)


def _unreadable(path: Path, trial: Path, exc: Exception) -> ModelError:
    """A damaged file of a stored trial: say which, and how to run the trial again."""
    reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return ModelError(f"damaged trial file ({reason}); delete {trial} and rerun to run that "
                      "trial again", file=str(path))
