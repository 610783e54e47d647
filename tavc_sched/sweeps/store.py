"""The results store of a sweep: a Parquet dataset partitioned by point, and a manifest.

Layout::

    DIR/manifest.json                              parameters, seeds, predictions, runs
    DIR/points/point=<id>/trial-000003.parquet     one row: trial 3 of point <id>

Every finished trial is one single-row Parquet file, written to a temporary name in
its point's directory and moved into place with :func:`os.replace`, so a reader never
sees half a trial and a trial is either there or not. A trial already present is never
written again, so a resumed or retried sweep cannot duplicate a row. The directories
follow the Hive convention (``point=<id>``), so any Parquet reader sees the point id
as a column.

The manifest (JSON, also replaced atomically, written only by the process driving the
sweep) records the sweep file and its *fingerprint* (base scenario, seed, hours,
backend, outcomes: what a result depends on besides its point), the code version, for
each point its parameters, scenario hash, seed entropy and prediction, and the timing
of each run. Opening a store for a sweep with another fingerprint is refused; a sweep
that adds points or trials extends the store.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import uuid
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from tavc_sched._errors import ModelError
from tavc_sched._io import write_json
from tavc_sched._provenance import code_version
from tavc_sched.simulation.batch.runner import scenario_hash
from tavc_sched.sweeps.spec import SweepSpec, canonical_json

__all__ = ["ResultStore", "MANIFEST", "TIMING_COLUMNS", "code_version", "load_results",
           "load_manifest"]

#: Name of the manifest file in a store.
MANIFEST = "manifest.json"
#: Columns of a trial row that describe how it ran, not what it found; they differ
#: between runs of the same trial and are left out when results are compared.
TIMING_COLUMNS = ("elapsed_s", "worker", "finished_at")
_FORMAT = 1
_KIND = "tavc-sweep"


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _hash(obj: Any) -> str:
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()


def _write_json_atomic(path: Path, data: Mapping[str, Any]) -> None:
    write_json(path, data, indent=1, sort_keys=True, allow_nan=True)


def load_manifest(root: str | os.PathLike[str]) -> dict[str, Any]:
    """The manifest of the store at ``root`` (``ModelError`` if it is not a sweep store).

    Examples
    --------
    >>> import tempfile
    >>> load_manifest(tempfile.mkdtemp())  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: ...manifest.json: not a sweep store (no manifest)
    """
    path = Path(root) / MANIFEST
    if not path.is_file():
        raise ModelError("not a sweep store (no manifest)", file=str(path))
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except json.JSONDecodeError as exc:
        raise ModelError(f"not valid JSON: {exc}", file=str(path)) from None
    if data.get("kind") != _KIND or data.get("format") != _FORMAT:
        raise ModelError(f"expected a {_KIND} manifest of format {_FORMAT}", file=str(path),
                         key="kind")
    return data


class ResultStore:
    """A sweep's results directory (see the module docstring).

    Examples
    --------
    >>> import tempfile
    >>> store = ResultStore(tempfile.mkdtemp())
    >>> store.write_trial("00ff", 0, {"x": 1.5})
    True
    >>> store.write_trial("00ff", 0, {"x": 9.9})     # already there: never rewritten
    False
    >>> store.finished("00ff"), store.read()[["point", "trial", "x"]].values.tolist()
    ({0}, [['00ff', 0, 1.5]])
    """

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root)
        self.points_dir = self.root / "points"

    # ------------------------------------------------------------------ trials

    def point_dir(self, point: str) -> Path:
        """Directory of one point's trial files."""
        return self.points_dir / f"point={point}"

    def trial_path(self, point: str, index: int) -> Path:
        """File of trial ``index`` of ``point``."""
        return self.point_dir(point) / f"trial-{int(index):06d}.parquet"

    def finished(self, point: str) -> set[int]:
        """Indices of the trials of ``point`` already in the store."""
        d = self.point_dir(point)
        if not d.is_dir():
            return set()
        return {int(p.stem.split("-", 1)[1]) for p in d.glob("trial-*.parquet")}

    def write_trial(self, point: str, index: int, row: Mapping[str, Any]) -> bool:
        """Write one trial row atomically; ``False`` (and nothing written) if it exists.

        The row gets ``point`` and ``trial`` columns (they override keys of that name).
        """
        path = self.trial_path(point, index)
        if path.exists():
            return False
        path.parent.mkdir(parents=True, exist_ok=True)
        record = {"point": point, "trial": int(index),
                  **{k: v for k, v in row.items() if k not in ("point", "trial")}}
        table = pa.Table.from_pylist([record])
        tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex}.tmp")
        try:
            pq.write_table(table, tmp)
            # Two writers of the same trial (a retried task whose first attempt also
            # reported back) write identical rows; whichever replace lands last wins,
            # and there is still exactly one file.
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return True

    def clean_temporaries(self) -> int:
        """Remove temporary files left by an interrupted writer; return how many."""
        n = 0
        if self.points_dir.is_dir():
            for tmp in self.points_dir.glob("point=*/.*.tmp"):
                tmp.unlink(missing_ok=True)
                n += 1
        for tmp in self.root.glob(f".{MANIFEST}.*.tmp"):
            tmp.unlink(missing_ok=True)
        return n

    def trial_files(self) -> list[Path]:
        """Every trial file, sorted by point directory and trial index."""
        if not self.points_dir.is_dir():
            return []
        return sorted(self.points_dir.glob("point=*/trial-*.parquet"))

    def read(self, columns: Iterable[str] | None = None) -> pd.DataFrame:
        """All trial rows as one DataFrame, sorted by point and trial.

        The files' schemas are unified first (a column missing from some files is null
        there; an integer parameter meeting a float one becomes float); if they cannot
        be unified (a string meeting a number), files are read one by one and
        concatenated by pandas.
        """
        files = [str(f) for f in self.trial_files()]
        if not files:
            return pd.DataFrame(columns=["point", "trial"])
        cols = None if columns is None else list(columns)
        schemas = [_readable(f, pq.read_schema) for f in files]  # names a damaged file
        try:
            schema = pa.unify_schemas(schemas, promote_options="permissive")
            df = ds.dataset(files, format="parquet", schema=schema).to_table(
                columns=cols).to_pandas()
        except (pa.ArrowInvalid, pa.ArrowTypeError, pa.ArrowNotImplementedError):
            df = pd.concat([_readable(f, lambda f: pq.read_table(f, columns=cols)).to_pandas()
                            for f in files], ignore_index=True)
        return df.sort_values(["point", "trial"], kind="stable").reset_index(drop=True)

    # ------------------------------------------------------------------ manifest

    @property
    def manifest_path(self) -> Path:
        """Path of the manifest."""
        return self.root / MANIFEST

    def manifest(self) -> dict[str, Any]:
        """The manifest (``ModelError`` if there is none)."""
        return load_manifest(self.root)

    def open_for(self, spec: SweepSpec, predictions: Mapping[str, Any]) -> dict[str, Any]:
        """Create or extend the manifest for ``spec``; return it.

        ``predictions`` maps point id to a JSON-able prediction. Raises ``ModelError``
        if the store holds a sweep with another fingerprint.
        """
        self.root.mkdir(parents=True, exist_ok=True)
        fingerprint = spec.fingerprint()
        fp_hash = _hash(fingerprint)
        if self.manifest_path.exists():
            manifest = self.manifest()
            known = _identity(manifest)
            old = {**manifest.get("fingerprint", {}), **known}
            new = {**fingerprint, **{k: v for k, v in _identity(spec).items() if k in known}}
            differ = sorted(k for k in set(old) | set(new)
                            if canonical_json(old.get(k)) != canonical_json(new.get(k)))
            if manifest.get("fingerprint_hash") != fp_hash and not differ:
                differ = ["fingerprint"]
            if differ:
                shown = "; ".join(f"{k}: {_short(old.get(k))} here, {_short(new.get(k))} "
                                  "requested" for k in differ if k in _IDENTITY)
                raise ModelError(
                    f"this store holds a different sweep (differs in {', '.join(differ)}"
                    + (f"; {shown}" if shown else "")
                    + f"); use another --out or delete {self.root}",
                    file=str(self.manifest_path), key="fingerprint")
        else:
            manifest = {
                "kind": _KIND, "format": _FORMAT, "name": spec.name, "created": _now(),
                "fingerprint": fingerprint, "fingerprint_hash": fp_hash,
                "points": {}, "runs": [],
            }
        manifest["sweep_file"] = spec.file
        manifest["sweep"] = json.loads(json.dumps(spec.source, default=str))
        manifest["parameters"] = sorted(spec.parameters)
        manifest["mode"] = spec.mode
        manifest["code_version"] = code_version()
        for p in spec.points:
            entry = manifest["points"].setdefault(p.id, {})
            entry["params"] = dict(p.params)
            entry["scenario_hash"] = scenario_hash(p.scenario)
            entry["values"] = {c.name: c.value for c in p.scenario.circuits}
            entry["seed"] = {"entropy": [spec.seed, int(p.id, 16)],
                             "spawn_key": "(trial index,)"}
            entry["trials"] = max(int(entry.get("trials", 0)), spec.trials)
            entry["prediction"] = predictions.get(p.id)
        self.clean_temporaries()
        _write_json_atomic(self.manifest_path, manifest)
        return manifest

    def record_run(self, manifest: dict[str, Any], run: Mapping[str, Any]) -> None:
        """Append a run record (timing, workers) to the manifest and write it."""
        manifest.setdefault("runs", []).append(dict(run))
        _write_json_atomic(self.manifest_path, manifest)


def _readable(path: str, read: Any) -> Any:
    """``read(path)``, a damaged trial file being a ``ModelError`` that names it."""
    try:
        return read(path)
    except (OSError, pa.ArrowException) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ModelError(f"damaged trial file ({reason}); delete it and rerun the sweep to run "
                         "that trial again", file=path) from None


#: What names a sweep besides its fingerprint: two sweeps that differ in these would
#: mix their rows in one store under one name (the fingerprint leaves them out so that a
#: store keeps the same hash as before; a grid may still grow new values on its axes).
_IDENTITY = ("name", "mode", "axes")


def _identity(source: Any) -> dict[str, Any]:
    """The sweep's name, ``grid``/``sample`` and varied keys, from a spec or a manifest."""
    if isinstance(source, SweepSpec):
        return {"name": source.name, "mode": source.mode, "axes": sorted(source.parameters)}
    out = {"name": source.get("name")}
    if "mode" in source:  # stores written before the mode was recorded hold none
        out["mode"] = source["mode"]
    if "parameters" in source:
        out["axes"] = sorted(source["parameters"])
    return out


def _short(value: Any) -> str:
    text = canonical_json(value)
    return text if len(text) <= 60 else text[:57] + "..."


def load_results(root: str | os.PathLike[str]) -> pd.DataFrame:
    """All trial rows of the store at ``root``, with the points' parameters.

    Examples
    --------
    >>> import tempfile
    >>> load_results(tempfile.mkdtemp())  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: ...manifest.json: not a sweep store (no manifest)
    """
    load_manifest(root)
    return ResultStore(root).read()
