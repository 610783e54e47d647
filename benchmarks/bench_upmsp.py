"""The public UPMSP-TWCT benchmark (R‖ΣwC): every instance of a folder, ours beside the published.

Per instance it prints our objective, status, bound, gap, time and nodes beside the
published branch-price-and-cut objective and time (``--results``), and ends with a
summary per size class: how many were proven, the median and the largest time, and the
ratio of our time to the published one (their machine, their solver: see
``../shared/benchmarks/upmsp-twct/README.md``; a ratio compares two machines).

Resumable: each finished instance is added to ``--out`` (a CSV, rewritten atomically),
and a rerun with the same solver and time limit skips the instances already there.
Instances run in ``--jobs`` local processes, or on a running Dask cluster
(``--scheduler tcp://host:8786``), as ``tavc sweep`` runs its trials.

Run: ``.venv/bin/python benchmarks/bench_upmsp.py ../shared/benchmarks/upmsp-twct/instances
--results ../shared/benchmarks/upmsp-twct/results-bpc [--time-limit 300] [--sizes 4x40,8x60]
[--jobs 1] [--out bench_upmsp.csv] [--plot FIG.png]`` (needs ``pip install ".[benchmarks]"`` for openpyxl).
``--smoke``: only the smallest size class of the folder, 10 s per instance (does it still run?).
"""

from __future__ import annotations

import argparse
import csv
import io
import statistics
import sys
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from tavc_sched._errors import ModelError
from tavc_sched._io import write_text
from tavc_sched.model import load_problem
from tavc_sched.model.upmsp import read_result, size_of

COLUMNS = ("instance", "m", "n", "k", "solver", "time_limit_s", "objective", "status",
           "best_bound", "gap", "runtime_s", "nodes", "published_objective", "published_s",
           "matches_published")


def solve_one(path: str, solver: str, time_limit: float) -> dict[str, Any]:
    """Solve one instance file; the CSV row (without the published columns)."""
    from tavc_sched.scheduling.solvers import solve

    problem = load_problem(path)
    start = time.perf_counter()
    result = solve(problem, solver=solver, time_limit=time_limit)
    wall = time.perf_counter() - start
    obj, bound = float(result.objective), float(result.best_bound)
    gap = 0.0 if obj == bound else (obj - bound) / abs(obj) if obj else float("nan")
    m, n, k = size_of(path) or (problem.m, problem.n, 0)
    return {"instance": Path(path).name, "m": m, "n": n, "k": k, "solver": result.solver,
            "time_limit_s": time_limit, "objective": obj, "status": result.status,
            "best_bound": bound, "gap": gap, "runtime_s": round(wall, 3), "nodes": result.nodes}


def published(results: Path | None, row: dict[str, Any]) -> dict[str, Any]:
    """The published objective and time of ``row``'s instance (empty if none)."""
    if results is None:
        return {"published_objective": "", "published_s": "", "matches_published": ""}
    path = results / f"{row['m']}_{row['n']}_result_{row['k']}.xlsx"
    if not path.is_file():
        return {"published_objective": "", "published_s": "", "matches_published": ""}
    try:
        pub = read_result(path, strict=False)  # only the objective and time are used
    except ModelError as exc:
        print(f"bench_upmsp: published result left out: {exc}", file=sys.stderr)
        return {"published_objective": "", "published_s": "", "matches_published": ""}
    proven = row["status"] == "optimal"
    return {"published_objective": pub.objective, "published_s": pub.time_s,
            "matches_published": (abs(row["objective"] - pub.objective) < 1e-6) if proven else ""}


def _load(out: Path) -> list[dict[str, Any]]:
    if not out.is_file():
        return []
    with out.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _save(out: Path, rows: list[dict[str, Any]]) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS)
    writer.writeheader()
    for row in sorted(rows, key=lambda r: (int(r["m"]), int(r["n"]), int(r["k"]))):
        writer.writerow({c: row.get(c, "") for c in COLUMNS})
    write_text(out, buf.getvalue())  # atomic: a killed run keeps the last complete file


def _line(row: dict[str, Any]) -> str:
    pub = row.get("published_objective", "")
    pub_s = row.get("published_s", "")
    return (f"{row['instance']:<22} {float(row['objective']):>12,.0f} {row['status']:<11} "
            f"bound {float(row['best_bound']):>12,.0f} gap {100 * float(row['gap']):6.2f} % "
            f"{float(row['runtime_s']):8.1f} s {int(row['nodes']):>6} nodes | published "
            + (f"{float(pub):>12,.0f} {float(pub_s):8.1f} s" if pub != "" else "-"))


def summary(rows: list[dict[str, Any]]) -> str:
    """Per size class: proven / run, median and max time, median ratio to the published."""
    by: dict[tuple[int, int], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        by[(int(r["m"]), int(r["n"]))].append(r)
    lines = [f"{'class':<9} {'proven':>7} {'median s':>9} {'max s':>8} {'published':>10} "
             f"{'median ratio':>12} {'= published':>12}",
             "(published: the largest published time of the class; ratio: ours / theirs,"
             " proven instances)"]
    for (m, n), group in sorted(by.items()):
        times = [float(r["runtime_s"]) for r in group]
        proven = sum(r["status"] == "optimal" for r in group)
        pubs = [float(r["published_s"]) for r in group if r.get("published_s") not in ("", None)]
        ratios = [float(r["runtime_s"]) / float(r["published_s"]) for r in group
                  if r.get("published_s") not in ("", None) and r["status"] == "optimal"]
        same = [r for r in group if str(r.get("matches_published")) in ("True", "true")]
        lines.append(
            f"{f'{m}x{n}':<9} {proven:>3}/{len(group):<3} {statistics.median(times):9.1f} "
            f"{max(times):8.1f} " + (f"{max(pubs):9.1f}s" if pubs else f"{'-':>10}")
            + (f" {statistics.median(ratios):12.2f}" if ratios else f" {'-':>12}")
            + f" {len(same):>8}/{sum(r.get('published_s') not in ('', None) for r in group)}")
    return "\n".join(lines)


def plot(rows: list[dict[str, Any]], out: Path) -> Path:
    """Time to optimality against n, one line per m (ours: median of the class; a class
    not proven everywhere is drawn at the time limit, hollow), the published beside."""
    from tavc_sched._io import save_figure
    from tavc_sched._plot import pyplot

    plt = pyplot()
    by: dict[int, dict[int, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        by[int(r["m"])][int(r["n"])].append(r)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for i, m in enumerate(sorted(by)):
        color = f"C{i}"
        ns = sorted(by[m])
        ours = [statistics.median(float(r["runtime_s"]) for r in by[m][n]) for n in ns]
        proven = [all(r["status"] == "optimal" for r in by[m][n]) for n in ns]
        ax.plot(ns, ours, "-", color=color, label=f"m = {m} (ours)")
        ax.scatter([n for n, ok in zip(ns, proven, strict=True) if ok],
                   [t for t, ok in zip(ours, proven, strict=True) if ok], color=color, zorder=3)
        ax.scatter([n for n, ok in zip(ns, proven, strict=True) if not ok],
                   [t for t, ok in zip(ours, proven, strict=True) if not ok], facecolors="none",
                   edgecolors=color, zorder=3)
        pub = [(n, statistics.median(float(r["published_s"]) for r in by[m][n]
                                     if r.get("published_s") not in ("", None)))
               for n in ns if any(r.get("published_s") not in ("", None) for r in by[m][n])]
        if pub:
            ax.plot(*zip(*pub, strict=True), "--", color=color, alpha=0.6, marker="x")
    ax.set_yscale("log")
    ax.set_xlabel("jobs n")
    ax.set_ylabel("time to optimality (s, median of the class)")
    ax.set_title("UPMSP-TWCT: ours (solid; hollow = not all proven, at the limit) "
                 "vs published (dashed)", fontsize=9)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    save_figure(fig, out, dpi=110)
    plt.close(fig)
    return out


def _instances(folder: Path, sizes: set[tuple[int, int]] | None) -> list[Path]:
    files = sorted((p for p in folder.glob("*.xlsx") if size_of(p) is not None),
                   key=lambda p: size_of(p))
    return [p for p in files if sizes is None or size_of(p)[:2] in sizes]


def _sizes(text: str | None) -> set[tuple[int, int]] | None:
    if not text:
        return None
    try:
        return {tuple(int(v) for v in s.lower().split("x")) for s in text.split(",")}
    except ValueError:
        raise SystemExit(f"bench_upmsp: --sizes: expected e.g. 4x40,8x60, got {text!r}") from None


def _runner(args: argparse.Namespace):
    """``submit(fn, *args) -> future`` and a closer: local processes or a Dask cluster."""
    if args.scheduler:
        from distributed import Client

        client = Client(args.scheduler)
        return client.submit, client.close
    if args.jobs > 1:
        pool = ProcessPoolExecutor(args.jobs)
        return pool.submit, pool.shutdown
    return None, lambda: None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=Path, help="folder of instance workbooks (M_N_TWCT_K.xlsx)")
    ap.add_argument("--results", type=Path, help="folder of published result workbooks")
    ap.add_argument("--time-limit", type=float, default=300.0, help="seconds per instance")
    ap.add_argument("--sizes", help="size classes to run, e.g. 4x40,8x60 (default: all)")
    ap.add_argument("--solver", default="auto", help="the solver (tavc solve --solver)")
    ap.add_argument("--jobs", type=int, default=1, help="local worker processes")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler")
    ap.add_argument("--out", type=Path, default=Path("bench_upmsp.csv"), help="results CSV")
    ap.add_argument("--plot", type=Path, help="also draw time to optimality against n (PNG)")
    ap.add_argument("--smoke", action="store_true",
                    help="the smallest size class only, --time-limit 10")
    args = ap.parse_args(argv)
    if not args.dir.is_dir():
        print(f"bench_upmsp: {args.dir}: not a folder of instances", file=sys.stderr)
        return 2
    if args.smoke:
        smallest = _instances(args.dir, None)[:1]
        args.sizes = ",".join("{}x{}".format(*size_of(p)[:2]) for p in smallest)
        args.time_limit = 10.0
    rows = _load(args.out)
    # A row counts as done for this run when it ran with this time limit and solver (a
    # row records the solver that ran, which "auto" accepts whatever it was).
    def this_run(r: dict[str, Any]) -> bool:
        return (float(r["time_limit_s"]) == args.time_limit
                and args.solver in ("auto", r["solver"]))

    done = {r["instance"] for r in rows if this_run(r)}
    todo = [p for p in _instances(args.dir, _sizes(args.sizes)) if p.name not in done]
    print(f"{len(todo)} instances to run, {len(done)} already in {args.out}", flush=True)
    for r in rows:
        if this_run(r):
            print(_line(r))
    submit, close = _runner(args)
    try:
        if submit is None:
            results = (solve_one(str(p), args.solver, args.time_limit) for p in todo)
        else:
            futures = [submit(solve_one, str(p), args.solver, args.time_limit) for p in todo]
            results = (f.result() for f in as_completed(futures))
        for row in results:
            row.update(published(args.results, row))
            rows.append(row)
            _save(args.out, rows)
            print(_line(row), flush=True)
    except KeyboardInterrupt:
        print(f"bench_upmsp: interrupted; {len(rows)} instances kept in {args.out}, rerun to "
              "resume", file=sys.stderr)
        return 130
    finally:
        close()
    print()
    ran = [r for r in rows if this_run(r)]  # another limit's rows stay in the CSV only
    print(summary(ran))
    if args.plot is not None and ran:
        print(f"figure: {plot(ran, args.plot)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
