"""Write ``upmsp_4_8_example.xlsx``: a small instance in the UPMSP-TWCT benchmark's format.

The public benchmark (Yu, Li, Baldacci et al., branch-price-and-cut for R‖ΣwC; see
``docs/scheduling.md``) is not shipped with this repository: its instances live outside
it (``../shared/benchmarks/upmsp-twct/``). So that ``tavc convert`` and ``tavc solve``
can be tried on a workbook of that format without it, this script generates one the
project owns: 4 unrelated machines and 8 jobs, drawn by the benchmark's generator
(:func:`tavc_sched.scheduling.instances.random_twct_problem`: ``p_ij`` uniform on
1..30, ``w_j`` on 1..100) with a fixed seed, written in the exact layout
:mod:`tavc_sched.model.upmsp` reads (sheet ``Weights``: job, weight; sheet ``Processing
times``: one row per machine) with fixed time stamps, so the file's bytes depend on the
values alone (for a given openpyxl and zlib). Needs openpyxl (``pip install
".[benchmarks]"``)::

    .venv/bin/python models/benchmarks/make_upmsp_example.py          # rewrite the file
    .venv/bin/python models/benchmarks/make_upmsp_example.py --check  # exit 1 if it differs

``tests/model/test_upmsp_example.py`` checks that the shipped file is what this writes.
"""

from __future__ import annotations

import argparse
import datetime
import sys
from pathlib import Path

#: The shipped workbook, beside this script.
OUT = Path(__file__).resolve().parent / "upmsp_4_8_example.xlsx"

#: Seed of the generator, machines, jobs.
SEED, MACHINES, JOBS = 20261224, 4, 8

#: The time stamp written into the workbook (its properties and zip entries).
TIMESTAMP = datetime.datetime(2026, 12, 24, 0, 0, 0)


def instance() -> tuple[list[int], list[list[int]]]:
    """The instance's weights ``w_j`` and processing times ``times[i][j]`` (machine, job).

    Returns
    -------
    tuple
        ``(weights, times)``, integers.

    Examples
    --------
    >>> w, p = instance()
    >>> len(w), len(p), len(p[0]), all(1 <= x <= 30 for row in p for x in row)
    (8, 4, 8, True)
    """
    import numpy as np

    from tavc_sched.scheduling.instances import random_twct_problem

    problem = random_twct_problem(np.random.default_rng(SEED), n=JOBS, m=MACHINES,
                                  name="upmsp_4_8_example")
    p = problem.processing_matrix()  # jobs x machines
    weights = [int(w) for w in problem.weights]
    times = [[int(p[j, i]) for j in range(JOBS)] for i in range(MACHINES)]
    return weights, times


def write(path: str | Path = OUT) -> Path:
    """Write the instance workbook to ``path`` (default: the shipped file) and return it."""
    from tavc_sched.model.upmsp import write_instance

    weights, times = instance()
    write_instance(path, weights=weights, times=times, timestamp=TIMESTAMP)
    return Path(path)


def main(argv: list[str] | None = None) -> int:
    """Rewrite the shipped workbook, or with ``--check`` compare it with a fresh one."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT, help=f"where to write (default {OUT})")
    parser.add_argument("--check", action="store_true",
                        help="write to a temporary file and exit 1 if --out differs from it")
    args = parser.parse_args(argv)
    if not args.check:
        print(write(args.out))
        return 0
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        fresh = write(Path(tmp) / OUT.name).read_bytes()
    same = args.out.is_file() and args.out.read_bytes() == fresh
    print(f"{args.out}: {'up to date' if same else 'differs from what this script writes'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
