"""How long the command line takes to start, beside a bare Python started in the same run.

    .venv/bin/python benchmarks/bench_cli_start.py [--repeat N]

Prints the median wall time of ``tavc --help`` and ``tavc validate
models/paper/table5.toml`` and of ``python -c pass`` (the floor: the interpreter's own
start), each run ``N`` times (default 15) in fresh processes, interleaved so that a busy
machine slows all three alike. The target (issue 14) is 0.3 s for both commands.
It runs the commands in the repository root, wherever it is started from. ``--smoke``:
one run of each (does it still run?), the same lines.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _command(*argv: str) -> list[str]:
    # The console script next to this interpreter if installed, else the module.
    script = Path(sys.executable).with_name("tavc")
    return [str(script), *argv] if script.exists() else [sys.executable, "-m", "tavc_sched.cli",
                                                         *argv]


def _time(cmd: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   check=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15, help="runs of each (default 15)")
    parser.add_argument("--smoke", action="store_true", help="one run of each (--repeat 1)")
    args = parser.parse_args()
    if args.smoke:
        args.repeat = 1
    cases = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "tavc --help": _command("--help"),
        "tavc validate models/paper/table5.toml": _command("validate", "models/paper/table5.toml"),
    }
    for cmd in cases.values():  # warm the file cache and the bytecode
        _time(cmd)
    times: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(max(1, args.repeat)):
        for label, cmd in cases.items():
            times[label].append(_time(cmd))
    floor = statistics.median(times["python -c pass"])
    print(f"median of {args.repeat} runs ({sys.executable})")
    for label, ts in times.items():
        med = statistics.median(ts)
        extra = "" if label.startswith("python") else f"   (+{med - floor:.3f} s over python)"
        print(f"  {label:<40} {med:6.3f} s{extra}")


if __name__ == "__main__":
    main()
