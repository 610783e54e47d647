"""The public UPMSP-TWCT benchmark's files (R‖ΣwC): instances and published results.

The benchmark of Yu, Li, Baldacci et al. (branch-price-and-cut for the unrelated parallel
machine scheduling problem) ships each instance as an ``.xlsx`` workbook:

* sheet ``Weights``: a header row (``Job``, ``Weights``), then one row per job ``j`` (numbered
  ``1 .. n``) with its weight ``w_j``;
* sheet ``Processing times``: a header row (``Machine\\Job``, ``1``, ``2``, ...), then one row
  per machine ``i`` (numbered ``1 .. m``) with ``p_ij`` for every job.

A result workbook has a sheet ``Solution Details`` with rows ``Objective Value`` and
``Total Running Time`` (seconds), and ``Processed Jobs`` (per machine, the job sequence).

:func:`instance_mapping` gives the problem's mapping (machines ``M1 ..``, jobs ``J1 ..``,
interaction ``unrelated``), as ``read_toml`` gives a TOML model's, and
:func:`~tavc_sched.model.load_problem` builds the problem from it, so ``tavc solve``,
``tavc validate`` and ``tavc convert`` take these files like the project's own models. Reading needs
openpyxl, an optional extra: ``pip install "tavc-sched[benchmarks]"``.

Examples
--------
>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "2_3_TWCT_1.xlsx")
>>> write_instance(path, weights=[3, 1, 2], times=[[4, 2, 6], [6, 5, 2]])
>>> data = instance_mapping(path)
>>> len(data["machines"]), [j["weight"] for j in data["jobs"]], data["interaction"]["times"]["J3"]
(2, [3.0, 1.0, 2.0], [6.0, 2.0])
"""

from __future__ import annotations

import datetime
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tavc_sched._errors import ModelError

__all__ = ["instance_mapping", "read_result", "write_instance", "PublishedResult", "size_of"]

WEIGHTS, TIMES = "Weights", "Processing times"
DETAILS, SEQUENCES = "Solution Details", "Processed Jobs"
#: The benchmark's file names: ``M_N_TWCT_K.xlsx`` (instance), ``M_N_result_K.xlsx`` (result).
_NAME = re.compile(r"^(\d+)_(\d+)_(TWCT|result)_(\d+)\.xlsx$")


def _openpyxl() -> Any:
    try:
        import openpyxl
    except ModuleNotFoundError:
        raise ModelError('reading .xlsx files needs openpyxl: pip install "tavc-sched[benchmarks]"',
                         key="xlsx") from None
    return openpyxl


def _sheets(path: str | Path, needed: Sequence[str]) -> dict[str, list[tuple]]:
    """The rows of the sheets ``needed`` of workbook ``path`` (values, not formulas)."""
    openpyxl = _openpyxl()
    path = Path(path)
    if path.is_dir():
        raise ModelError("is a directory, expected an .xlsx workbook", file=str(path))
    try:
        book = openpyxl.load_workbook(path, read_only=True, data_only=True)
    except FileNotFoundError:
        raise ModelError("no such file", file=str(path)) from None
    except Exception as exc:  # zipfile.BadZipFile, KeyError, InvalidFileException, ...
        raise ModelError(f"not a readable .xlsx workbook ({type(exc).__name__})",
                         file=str(path)) from None
    try:
        missing = [s for s in needed if s not in book.sheetnames]
        if missing:
            raise ModelError(f"no sheet {missing[0]!r}; expected the sheets "
                             f"{', '.join(repr(s) for s in needed)}", file=str(path))
        return {s: [tuple(r) for r in book[s].iter_rows(values_only=True)] for s in needed}
    finally:
        book.close()


def _cell(value: Any, *, file: str, sheet: str, row: int, col: int, what: str,
          integer: bool = False) -> float:
    where = f"{sheet}!{_column(col)}{row}"
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ModelError(f"expected {what}, got {value!r}", file=file, key=where)
    if integer and value != int(value):
        raise ModelError(f"expected {what}, got {value!r}", file=file, key=where)
    if not integer and value <= 0:
        raise ModelError(f"expected {what}, got {value!r}", file=file, key=where)
    return float(value)


def _column(col: int) -> str:
    """Spreadsheet column letters of 1-based column ``col`` (``1 -> A``, ``27 -> AA``)."""
    out = ""
    while col:
        col, r = divmod(col - 1, 26)
        out = chr(65 + r) + out
    return out


def _rows(rows: list[tuple]) -> list[tuple]:
    # Trailing empty rows (a sheet's used range may extend past the data) are not data.
    while rows and all(v is None for v in rows[-1]):
        rows.pop()
    return rows


def _numbered(rows: list[tuple], *, file: str, sheet: str, what: str) -> list[tuple]:
    """The data rows below a header, each numbered ``1, 2, ...`` in its first cell."""
    body = _rows(rows)[1:]
    if not body:
        raise ModelError(f"no {what} rows below the header", file=file, key=f"{sheet}!A2")
    for i, row in enumerate(body, start=1):
        _cell(row[0], file=file, sheet=sheet, row=i + 1, col=1, integer=True,
              what=f"the {what} number {i}")
        if int(row[0]) != i:
            raise ModelError(f"expected the {what} number {i}, got {row[0]!r}", file=file,
                             key=f"{sheet}!A{i + 1}")
    return body


def instance_mapping(path: str | Path) -> dict[str, Any]:
    """The problem mapping of a UPMSP-TWCT instance workbook (what ``problem_from_mapping``
    and so :func:`~tavc_sched.model.load_problem` take).

    Every cell is checked: an error names the file, the sheet and the cell (``Processing
    times!C3``) and what was expected there.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "bad.xlsx")
    >>> write_instance(path, weights=[3, 1], times=[[4, "x"]])
    >>> instance_mapping(path)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: ...bad.xlsx: Processing times!C2: expected a positive processing time, got 'x'
    """
    file = str(path)
    sheets = _sheets(path, (WEIGHTS, TIMES))
    jobs = _numbered(sheets[WEIGHTS], file=file, sheet=WEIGHTS, what="job")
    weights = [_cell(r[1] if len(r) > 1 else None, file=file, sheet=WEIGHTS, row=i + 2, col=2,
                     what="a positive weight") for i, r in enumerate(jobs)]
    n = len(weights)
    machines = _numbered(sheets[TIMES], file=file, sheet=TIMES, what="machine")
    header = sheets[TIMES][0]
    labels = [v for v in header[1:] if v is not None]
    if labels != list(range(1, n + 1)):
        raise ModelError(f"expected the header to number the {n} jobs of sheet {WEIGHTS!r} "
                         f"(1 .. {n}), got {len(labels)} columns", file=file, key=f"{TIMES}!B1")
    times = [[_cell(row[j + 1] if len(row) > j + 1 else None, file=file, sheet=TIMES,
                    row=i + 2, col=j + 2, what="a positive processing time")
              for j in range(n)] for i, row in enumerate(machines)]
    name = Path(path).stem
    return {
        "problem": {"name": name, "description": f"UPMSP-TWCT instance {name}: "
                    f"{len(times)} unrelated machines, {n} jobs (R||sum wC)"},
        "machines": [{"name": f"M{i + 1}"} for i in range(len(times))],
        "jobs": [{"name": f"J{j + 1}", "weight": w} for j, w in enumerate(weights)],
        "interaction": {"kind": "unrelated",
                        "times": {f"J{j + 1}": [times[i][j] for i in range(len(times))]
                                  for j in range(n)}},
    }


@dataclass(frozen=True)
class PublishedResult:
    """A result workbook of the benchmark: the objective and the authors' time."""

    objective: float
    time_s: float
    #: Per machine, its jobs (1-based) in order; ``None`` for a cell that is no job list
    #: (read with ``strict=False``: some published cells were turned into dates).
    sequences: tuple[tuple[int, ...] | None, ...]


def read_result(path: str | Path, *, strict: bool = True) -> PublishedResult:
    """The :class:`PublishedResult` of a result workbook (``M_N_result_K.xlsx``).

    ``strict=False`` keeps a job-list cell that does not read as one as ``None`` instead
    of raising (the published ``16_80_result_11.xlsx`` holds a date there, as a
    spreadsheet program turned a list such as ``3, 15, 2031`` into one); the objective
    and time are always checked.

    Examples
    --------
    >>> import os, tempfile
    >>> import openpyxl
    >>> path = os.path.join(tempfile.mkdtemp(), "2_3_result_1.xlsx")
    >>> book = openpyxl.Workbook(); ws = book.active; ws.title = "Solution Details"
    >>> ws.append(["Objective Value", 42]); ws.append(["Total Running Time", 0.5])
    >>> seq = book.create_sheet("Processed Jobs")
    >>> seq.append(["Machine 1", "2, 3"]); seq.append(["Machine 2", "1"]); book.save(path)
    >>> read_result(path)
    PublishedResult(objective=42.0, time_s=0.5, sequences=((2, 3), (1,)))
    """
    file = str(path)
    sheets = _sheets(path, (DETAILS, SEQUENCES))
    details = {row[0]: row[1] if len(row) > 1 else None for row in _rows(sheets[DETAILS])
               if row and row[0] is not None}
    values = []
    for i, label in enumerate(("Objective Value", "Total Running Time")):
        if label not in details:
            raise ModelError(f"no row {label!r}", file=file, key=DETAILS)
        row = list(details).index(label) + 1
        values.append(_cell(details[label], file=file, sheet=DETAILS, row=row, col=2,
                            what="a positive number" if i == 0 else "a positive time"))
    sequences = []
    for r, row in enumerate(_rows(sheets[SEQUENCES]), start=1):
        text = "" if len(row) < 2 or row[1] is None else str(row[1])
        try:
            if not isinstance(row[1] if len(row) > 1 else None, int | str | type(None)):
                raise ValueError(text)
            sequences.append(tuple(int(t) for t in text.replace(" ", "").split(",") if t))
        except ValueError:
            if not strict:
                sequences.append(None)
                continue
            raise ModelError(f"expected a comma-separated job list, got {text!r}", file=file,
                             key=f"{SEQUENCES}!B{r}") from None
    return PublishedResult(values[0], values[1], tuple(sequences))


def size_of(path: str | Path) -> tuple[int, int, int] | None:
    """``(m, n, k)`` of a benchmark file name (``4_40_TWCT_11.xlsx`` -> ``(4, 40, 11)``).

    Examples
    --------
    >>> size_of("4_40_TWCT_11.xlsx"), size_of("12_100_result_3.xlsx"), size_of("x.xlsx")
    ((4, 40, 11), (12, 100, 3), None)
    """
    match = _NAME.match(Path(path).name)
    return None if match is None else (int(match[1]), int(match[2]), int(match[4]))


def write_instance(path: str | Path, *, weights: Sequence[Any], times: Sequence[Sequence[Any]],
                   timestamp: datetime.datetime | None = None) -> None:
    """Write an instance workbook in the benchmark's layout (``times[i][j]`` = ``p_ij``).

    For tests and for sharing a problem with the benchmark's tools; values are written as
    given (a test may write a bad cell on purpose).

    Parameters
    ----------
    path
        The ``.xlsx`` file to write.
    weights
        ``w_j`` per job.
    times
        ``p_ij``: one row per machine, one value per job.
    timestamp
        When given, the workbook's created and modified properties and every entry of
        its zip archive carry this time instead of now, so the bytes depend on the
        values alone (with the same openpyxl and zlib): a file a repository ships can
        be regenerated and compared (``models/benchmarks/make_upmsp_example.py``).

    Examples
    --------
    >>> import datetime, os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> when = datetime.datetime(2000, 1, 1)
    >>> for name in ("a.xlsx", "b.xlsx"):
    ...     write_instance(os.path.join(d, name), weights=[1, 2], times=[[3, 4]], timestamp=when)
    >>> open(os.path.join(d, "a.xlsx"), "rb").read() == open(os.path.join(d, "b.xlsx"), "rb").read()
    True
    """
    openpyxl = _openpyxl()
    book = openpyxl.Workbook()
    ws = book.active
    ws.title = WEIGHTS
    ws.append(["Job", "Weights"])
    for j, w in enumerate(weights, start=1):
        ws.append([j, w])
    pt = book.create_sheet(TIMES)
    pt.append(["Machine\\Job", *range(1, len(weights) + 1)])
    for i, row in enumerate(times, start=1):
        pt.append([i, *row])
    if timestamp is None:
        book.save(path)
    else:
        _save_at(book, path, timestamp)


def _save_at(book: Any, path: str | Path, when: datetime.datetime) -> None:
    """Save ``book`` with every time stamp in it set to ``when`` (see :func:`write_instance`).

    ``Workbook.save`` sets the modified property to now, ``ZipFile.writestr`` stamps each
    entry with the current time and ``ZipFile.write`` (openpyxl's worksheets, from
    temporary files) with the file's; this writes through openpyxl's ``ExcelWriter``
    into a zip file that stamps ``when`` instead.
    """
    import zipfile

    from openpyxl.writer.excel import ExcelWriter

    from tavc_sched._io import write_with

    stamp = (when.year, when.month, when.day, when.hour, when.minute, when.second)

    class _Stamped(zipfile.ZipFile):
        def writestr(self, zinfo_or_arcname: Any, data: Any, compress_type: Any = None,
                     compresslevel: Any = None) -> None:
            if not isinstance(zinfo_or_arcname, zipfile.ZipInfo):
                info = zipfile.ZipInfo(zinfo_or_arcname, date_time=stamp)
                info.compress_type = self.compression
                info.external_attr = 0o600 << 16  # what ZipFile.writestr gives a name
                zinfo_or_arcname = info
            super().writestr(zinfo_or_arcname, data, compress_type, compresslevel)

        def write(self, filename: Any, arcname: Any = None, compress_type: Any = None,
                  compresslevel: Any = None) -> None:
            # openpyxl writes each worksheet from a temporary file: its mtime is now.
            with open(filename, "rb") as fh:
                self.writestr(str(arcname or filename), fh.read(), compress_type,
                              compresslevel)

    book.properties.created = when
    book.properties.modified = when

    def write(tmp: Path) -> None:
        ExcelWriter(book, _Stamped(tmp, "w", zipfile.ZIP_DEFLATED, allowZip64=True)).save()

    write_with(path, write)
