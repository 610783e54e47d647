"""Every script in ``benchmarks/`` still runs (issue 29: benchmarks rot unseen).

Each script is found by glob, so a new one is covered without an entry here: it runs
with ``--smoke`` (every script takes it: its smallest size, the same printed lines) in a
subprocess, with a timeout, and must exit 0 and print something. A script listed in
``CASES`` is also held to the lines it promises (its column names and line formats are
public: whoever tracks the figures parses them). A module without a ``__main__`` block
(a helper of the scripts, such as ``simpy_circuits.py``) is imported, no more.

A script that needs what the default tests must not depend on skips, saying why: an
optional extra (OR-Tools, SimPy, pygambit, openpyxl) that is not installed, the shared
benchmark data at ``../shared/benchmarks/``, the repository's history. A script that
fails on a missing optional extra only after its own imports (``simpy_circuits``
imports SimPy when a SimPy model first runs) skips too, so its other imports are
checked all the same; any other import error fails.
"""

from __future__ import annotations

import importlib.util
import os
import re
import signal
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from subprocesses import REPO

BENCH = REPO / "benchmarks"
SCRIPTS = sorted(BENCH.glob("*.py"))
#: Optional extras a script may need: top-level module -> how to install it.
OPTIONAL = {"ortools": ".[bench]", "simpy": ".[bench]", "pygambit": ".[gambit]",
            "openpyxl": ".[benchmarks]", "pettingzoo": ".[rl]", "gymnasium": ".[rl]"}
UPMSP = REPO.parent / "shared" / "benchmarks" / "upmsp-twct"
TIMEOUT_S = 240  # a cold numba cache compiles the kernels first
_MISSING = re.compile(r"^ModuleNotFoundError: No module named '([\w.]+)'", re.M)
_N = r"[\d,]+(?:\.\d+)?"  # a printed number


def _absent(module: str) -> bool:
    return importlib.util.find_spec(module) is None


def _no_upmsp_data() -> str | None:
    if not (UPMSP / "instances").is_dir():
        return f"needs the shared UPMSP-TWCT benchmark data at {UPMSP} (not in this checkout)"
    return None


def _no_history(rev: str) -> Callable[[], str | None]:
    def check() -> str | None:
        found = subprocess.run(["git", "cat-file", "-e", f"{rev}^{{commit}}"], cwd=REPO,
                               capture_output=True)
        return None if found.returncode == 0 else (
            f"needs the repository's history: the baseline revision {rev} is not in this clone")
    return check


@dataclass(frozen=True)
class Case:
    """How one script runs at its smallest size and what it must print."""

    args: tuple[str, ...] = ("--smoke",)  # "{tmp}" stands for a fresh temporary folder
    lines: tuple[str, ...] = ()  # regular expressions, each matching a whole stdout line
    modules: tuple[str, ...] = ()  # optional extras it cannot run without (skip if absent)
    needs: Callable[[], str | None] | None = None  # a reason to skip, or None
    files: dict[str, str] = field(default_factory=dict)  # file in {tmp} -> its first line
    slow: bool = False  # over 10 s


def _keys(*pairs: tuple[str, str]) -> tuple[str, ...]:
    """``key value`` lines of bench_games (the key padded to 32 columns)."""
    return tuple(rf"{re.escape(k)} +{v}" for k, v in pairs)


def _engine_case() -> Case:
    labels = ("bare simulation: fixed 3:3 allocation, exponential, congestion 0",
              "bare simulation: fixed 3:3, lognormal cv 0.3, congestion 0.2",
              "full learning trial: base.toml, Q-learning, epsilon-greedy 0.1")
    names = ("engine, kernel decides", "engine, Python decides", "engine, plug-in (WoLF-PHC)",
             "pure-Python loop (oracle)", "SimPy model")
    # No modules=("simpy",): without SimPy it runs up to its first SimPy model (after all
    # its imports) and skips on the missing module.
    return Case(lines=(
        rf"kernel ready in {_N} s \(numba cache load, or the compile on a cold cache\); "
        rf"plain SimPy closed cycle now: {_N} events/s",
        *(rf"== {re.escape(label)}: batches of 2 trials, 1 repeats, interleaved; medians over "
          "repeats" for label in labels),
        *(rf"{re.escape(name)} *: {_N} s/trial \(min {_N}\), +{_N} events/s, {_N} traversals/trial"
          for name in names),
        rf"ratio of median events/s: kernel/SimPy {_N}x, kernel/Python decisions {_N}x, "
        rf"Python decisions/pure-Python loop {_N}x",
        *(rf"-- {re.escape(label)}: engine vs SimPy \(95 % t intervals over trials\)"
          for label in labels[:2]),
        r"   mean traversal s, circuit 0 *: engine .* \+- .*, SimPy .* \+- .*  (agree|DIFFER)",
        r"   traversals per trial *: engine .* (agree|DIFFER)",
        r"deterministic 4:2 allocation, distinct speeds, congestion 0.2, 0.2 h: \d+ engine "
        r"visits, \d+ SimPy visits, same sequence: True, max time difference .* s",
        r"== targets \(all measured in this run\)",
        rf"learning trial <= 0.05 s: (met|NOT met) \(kernel median {_N} s; Python decisions "
        rf"{_N} s, plug-in {_N} s, pure-Python loop {_N} s\)",
        rf"bare simulation kernel/SimPy events/s >= 10x: (met|NOT met) \({_N}x\)",
        rf"full learning trial kernel/SimPy events/s >= 10x: (met|NOT met) \({_N}x\)",
        r"deterministic cross-check: passed",
    ))


def _games_case() -> Case:
    gambit = (("gambit_agrees", "True"),) if not _absent("pygambit") else (("gambit_error", ".+"),)
    graphs = [(f"{n}x{k}", k**n) for n, k in ((6, 3), (8, 2), (5, 4))]
    return Case(lines=_keys(
        ("build_8x3_s", _N), ("pure_8x3_s", _N), ("pure_8x3_profiles", "6561"),
        ("pure_8x3_equilibria", r"\d+"), ("pure_8x3_target_met", "(True|False)"),
        ("pure_6x3_s", _N), *gambit,
        *((f"{key}_{size}_{what}", pattern) for size, profiles in graphs
          for key, what, pattern in (("arcs", "s", _N), ("arcs", "count", r"\d+"),
                                     ("sinks", "s", _N), ("sinks", "profiles", str(profiles)),
                                     ("sinks", "equilibria", r"[1-9]\d*"))),
        ("networkx_graph_6x3_s", _N), ("networkx_graph_6x3_edges", r"\d+"),
    ))


def _scheduling_case() -> Case:
    classical = () if _absent("ortools") else (
        r"classical R3\|\|ΣwC, 12 jobs \(target <= 1 s\):",
        rf"  R3\|\|ΣwC n=12 #0: optimum {_N}  ours agree: True  cp-sat \w+ {_N} consistent: "
        rf"True  enumerate {_N}s  milp {_N}s  branch_price {_N}s  cp-sat {_N}s",
        rf"  -> cp-sat +median +{_N} s  max +{_N} s",
        r"classical R4\|\|ΣwC, 20 jobs \(target <= 10 s\):",
        r"  R4\|\|ΣwC n=20 #0: optimum .* ours agree: True .* consistent: True .*",
    )
    return Case(
        # Without OR-Tools (CP-SAT, the reference of the classical rows) the other rows run.
        args=("--smoke",) if classical else ("--smoke", "--rows", "twct40,interaction"),
        lines=(
            r"bench_scheduling: .*; 1 instances per row, seed 0",
            rf"  \(warm-up solve incl. numba load/compile: {_N} s\)",
            *classical,
            r"classical R4\|\|ΣwC, 40 jobs, p on 1..30, w on 1..100 \(target <= 10 s\):",
            rf"  R4\|\|ΣwC n=40 #0: branch_price optimal {_N} gap {_N}% nodes \d+ {_N}s \| milp "
            rf"\(1 s limit\) \w+ {_N} bound {_N} gap {_N}% {_N}s \| consistent: True",
            rf"  -> branch_price median +{_N} s  max +{_N} s  proven 1/1",
            r"R_ID count-based, 3 machines, 8 jobs \(target <= 10 s\):",
            *(rf"  P_ID3\|sc\|ΣwC \({kind}\) n=8 #0: optimal {_N} \(re-evaluated {_N}\) nodes "
              rf"\d+ optimum uses an idle wait: (True|False)  {_N}s" for kind in ("mild", "strong")),
            rf"  -> bnb +median +{_N} s  max +{_N} s  nodes median \d+",
        ))


def _case_table() -> dict[str, Case]:
    checks = ("theorem1", "learning", "slots", "errata")
    scales = ("0.001", "0.0003", "0.0001", "3e-05", "1e-05")
    return {
        "bench_cli_start.py": Case(lines=(
            r"median of 1 runs \(.+\)",
            rf"  python -c pass +{_N} s",
            rf"  tavc --help +{_N} s   \(\+-?{_N} s over python\)",
            rf"  tavc validate models/paper/table5.toml +{_N} s   \(\+-?{_N} s over python\)",
        )),
        "bench_engine.py": _engine_case(),
        "bench_games.py": _games_case(),
        "bench_metrics.py": Case(needs=_no_history("f317f2f"), lines=(
            r"base experiment, 3 runs x 20 trials of 10 h; best of 1; baseline f317f2f",
            r"metric +old s +new s +speed-up  identical",
            *(rf"{name} +{_N} +{_N} +{_N}x  yes" for name in (
                "state_time_distribution", "traversal_time_summary", "eq9_check", "performance",
                "measured_completion_frequencies")),
            rf"sum +{_N} +{_N} +{_N}x",
            rf"analyse\(base\): first call {_N} s, again on the same logs \(memo\) {_N} s",
        )),
        "bench_mva.py": Case(lines=(
            r"single class \(3 fcfs \+ think; ld column adds a 2-server station\)",
            r" +N +exact s +load-dep +schweitz +ld net s +schw err",
            rf" +100 +{_N} +{_N}x +{_N}x +{_N} +{_N}e[-+]\d+",
            r"three classes, three fcfs stations, population \(n, n, n\)",
            r" +n +vectors +exact s +schweitz +ratio +schw err",
            rf" +5 +216 +{_N} +{_N} +{_N}x +{_N}e[-+]\d+",
        )),
        "bench_reproduce.py": Case(slow=True, lines=(
            rf"reference: one base experiment \(60 trials of 10 h\), {_N} s",
            rf"tavc reproduce --quick: {_N} s wall \(before: 53.2 s\), [1-9]\d* simulated trials "
            rf"\({_N} x the reference\); target 20 s",
            r"  check +now +before",
            *(rf"  {check} +{_N} s +{_N} s" for check in checks),
        )),
        "bench_scheduling.py": _scheduling_case(),
        "bench_spatial.py": Case(lines=(
            r"scenario base: 6 robots, dt = 0.1 s, 1 trials x 0.01 h, all workers, median of 1",
            rf"start-up \(numba compile or cache load\): {_N} s",
            r"kernel +wall s +robot-steps/s +real-time factor +20 x 10 h x 6 robots at this rate",
            *(rf"{name} +{_N} +{_N} +{_N} x +{_N} s" for name in ("current", "reference")),
            rf"speed-up {_N} x; logs identical: yes",
            r"traversals \d+ \(\d+ per trial-hour\); target: 20 x 10 h x 6 robots in <= 60 s",
        )),
        "bench_sweeps.py": Case(slow=True, lines=(
            rf"machine: \d+ cores; load average {_N}",
            *(rf"{n} worker\(s\): 20 trials x 0.1 h in {_N} s = {_N} trials/s \({_N} s per trial "
              rf"on a worker, workers busy \d+%; load average now {_N}\)" for n in (1, 2)),
            rf"speed-up 1 -> 2 workers: {_N}x \(efficiency \d+%\); .*",
            r"rows identical on 1 and 2 workers: True",
            rf"large sweep: 20 trials x 0.1 h on 2 workers in {_N} s including cluster start-up "
            rf"\({_N} trials/s\)",
        )),
        "bench_trial_store.py": Case(lines=(
            r" hours +rows +save arrow +save parquet +ratio +load arrow +load parquet +ratio",
            rf" +0.1 +\d+ +{_N}ms +{_N}ms +{_N}x +{_N}ms +{_N}ms +{_N}x",
        )),
        "bench_upmsp.py": Case(
            args=(str(UPMSP / "instances"), "--results", str(UPMSP / "results-bpc"), "--smoke",
                  "--out", "{tmp}/bench_upmsp.csv", "--plot", "{tmp}/bench_upmsp.png"),
            modules=("openpyxl",), needs=_no_upmsp_data,
            files={"bench_upmsp.csv": "instance,m,n,k,solver,time_limit_s,objective,status,"
                   "best_bound,gap,runtime_s,nodes,published_objective,published_s,"
                   "matches_published"},
            lines=(
                r"[1-9]\d* instances to run, 0 already in .*bench_upmsp.csv",
                rf"\d+_\d+_TWCT_\d+\.xlsx +{_N} \w+ +bound +{_N} gap +{_N} % +{_N} s +\d+ nodes "
                rf"\| published( +{_N} +{_N} s|-)",
                r"class +proven +median s +max s +published +median ratio += published",
                r"\(published: the largest published time of the class; ratio: ours / theirs, "
                r"proven instances\)",
                rf"\d+x\d+ +\d+/\d+ +{_N} +{_N} +.*",
                r"figure: .*bench_upmsp.png",
            )),
        "softmax_exploration.py": Case(lines=(
            r"reward_scale  mean P\(non-greedy\)  median  fast on high  slow on high",
            *(rf" *{re.escape(s)} +{_N} +{_N} +{_N} +{_N}" for s in scales),
        )),
    }


CASES = _case_table()


def _is_script(path: Path) -> bool:
    return re.search(r"^if __name__ == ['\"]__main__['\"]:", path.read_text(encoding="utf-8"),
                     re.M) is not None


def _params():
    for path in SCRIPTS:
        case = CASES.get(path.name, Case())
        marks = [pytest.mark.slow] if case.slow else []
        yield pytest.param(path, case, marks=marks, id=path.stem)


def _run(argv: list[str], env: dict[str, str]) -> subprocess.CompletedProcess:
    """Run ``argv`` in its own process group: on a timeout the whole group is killed
    (a script's own subprocesses and Dask workers too)."""
    proc = subprocess.Popen(argv, cwd=REPO, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, encoding="utf-8",
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        pytest.fail(f"{' '.join(argv[1:])}: no exit within {TIMEOUT_S} s\n--- stdout\n{out}"
                    f"\n--- stderr\n{err[-3000:]}")
    return subprocess.CompletedProcess(argv, proc.returncode, out, err)


def _skip_on_missing_extra(name: str, result: subprocess.CompletedProcess) -> None:
    """Skip when the run failed on an optional extra that is not installed."""
    if result.returncode == 0:
        return
    for module in _MISSING.findall(result.stderr):
        top = module.split(".")[0]
        if top in OPTIONAL and _absent(top):
            pytest.skip(f"{name} needs {top}: pip install '{OPTIONAL[top]}'")


def test_the_glob_finds_the_scripts():
    """The glob finds the scripts (an empty folder or a wrong path would pass vacuously)."""
    scripts = [p.name for p in SCRIPTS if _is_script(p)]
    assert "bench_engine.py" in scripts and len(scripts) >= 10, scripts
    for name in CASES:
        assert (BENCH / name).is_file(), f"CASES names {name}, which is not in benchmarks/"


@pytest.mark.parametrize(("path", "case"), list(_params()))
def test_benchmark_runs_at_its_smallest_size(path: Path, case: Case, tmp_path, checkout_env):
    env = checkout_env(PYTHONIOENCODING="utf-8", MPLBACKEND="Agg")
    if not _is_script(path):
        # A helper of the scripts: it must import (as the scripts import it).
        code = f"import sys; sys.path.insert(0, {str(BENCH)!r}); import {path.stem}"
        result = _run([sys.executable, "-c", code], env)
        _skip_on_missing_extra(path.name, result)
        assert result.returncode == 0, f"import {path.stem} failed:\n{result.stderr[-3000:]}"
        return
    for module in case.modules:
        if _absent(module):
            pytest.skip(f"{path.name} needs {module}: pip install '{OPTIONAL[module]}'")
    reason = case.needs() if case.needs else None
    if reason:
        pytest.skip(f"{path.name} {reason}")
    args = [a.replace("{tmp}", str(tmp_path)) for a in case.args]
    result = _run([sys.executable, str(path), *args], env)
    _skip_on_missing_extra(path.name, result)
    shown = (f"{path.name} {' '.join(args)}\n--- stdout\n{result.stdout}\n--- stderr\n"
             f"{result.stderr[-3000:]}")
    assert result.returncode == 0, f"exit status {result.returncode}: {shown}"
    assert result.stdout.strip(), f"no output: {shown}"
    missing = [p for p in case.lines if re.search(rf"^{p}$", result.stdout, re.M) is None]
    assert not missing, "lines not printed (as regular expressions):\n  " + "\n  ".join(
        missing) + f"\n{shown}"
    for name, first in case.files.items():
        written = tmp_path / name
        assert written.is_file(), f"{name} not written: {shown}"
        assert written.read_text(encoding="utf-8").splitlines()[0] == first, name
