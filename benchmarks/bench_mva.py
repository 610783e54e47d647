"""Time exact, load-dependent, Schweitzer and multi-class MVA for growing populations.

Run: ``.venv/bin/python benchmarks/bench_mva.py [--quick | --smoke]`` (``--smoke``: the
smallest sizes, does it still run?). Prints seconds per
solution, the ratio to the exact single-class solution of the same network and
population measured in the same run, and Schweitzer's relative throughput error.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from tavc_sched.simulation.theory.mva import ClosedNetwork, Station, lattice_size, mva


def _timed(fn, repeat: int = 3) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def single_class(sizes: list[int]) -> None:
    net = ClosedNetwork([Station("cpu", demand=0.4), Station("disk1", demand=0.3),
                         Station("disk2", demand=0.24),
                         Station("pair", "ld", demand=0.5, rate_multiplier=[1, 2])],
                        think_time=10.0)
    plain = ClosedNetwork(net.stations[:3], think_time=10.0)
    print("single class (3 fcfs + think; ld column adds a 2-server station)")
    print(f"{'N':>6}{'exact s':>11}{'load-dep':>10}{'schweitz':>10}{'ld net s':>11}"
          f"{'schw err':>11}")
    for n in sizes:
        t_exact, exact = _timed(lambda n=n: mva(plain, n, "exact"))
        t_ld, _ = _timed(lambda n=n: mva(plain, n, "load-dependent"))
        t_sch, sch = _timed(lambda n=n: mva(plain, n, "schweitzer"))
        t_ldnet, _ = _timed(lambda n=n: mva(net, n, "exact"))
        err = abs(sch.throughput[0] - exact.throughput[0]) / exact.throughput[0]
        print(f"{n:>6}{t_exact:11.4f}{t_ld / t_exact:9.1f}x{t_sch / t_exact:9.2f}x"
              f"{t_ldnet:11.4f}{err:11.2e}")


def multi_class(sizes: list[int]) -> None:
    rng = np.random.default_rng(0)
    demands = rng.uniform(0.2, 1.0, (3, 3))
    net = ClosedNetwork([Station(f"q{i}", demand=demands[i]) for i in range(3)],
                        classes=["a", "b", "c"], think_time=[2.0, 3.0, 4.0])
    print("\nthree classes, three fcfs stations, population (n, n, n)")
    print(f"{'n':>6}{'vectors':>10}{'exact s':>11}{'schweitz':>11}{'ratio':>9}{'schw err':>11}")
    for n in sizes:
        pop = [n, n, n]
        t_exact, exact = _timed(lambda pop=pop: mva(net, pop, "exact"), repeat=1)
        t_sch, sch = _timed(lambda pop=pop: mva(net, pop, "schweitzer"))
        err = np.max(np.abs(sch.throughput - exact.throughput) / exact.throughput)
        print(f"{n:>6}{lattice_size(pop):>10}{t_exact:11.4f}{t_sch:11.5f}"
              f"{t_exact / t_sch:8.0f}x{err:11.2e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes only")
    parser.add_argument("--smoke", action="store_true", help="the smallest sizes only")
    args = parser.parse_args()
    if args.smoke:
        single_class([10, 100])
        multi_class([2, 5])
        return
    single_class([10, 100, 300] if args.quick else [10, 100, 1000, 3000])
    multi_class([2, 5, 10] if args.quick else [2, 5, 10, 20, 40, 60])


if __name__ == "__main__":
    main()
