"""Run the paper checks, resume them, and write the report (``tavc reproduce``).

Each check's result is stored atomically under ``DIR/checks/<name>/`` with the settings
it ran with; a rerun with the same settings loads it instead of running it again, so an
interrupted reproduce resumes where it stopped (simulation trials resume trial by trial
through the runner's store under ``DIR/trials/``). ``DIR/reproduce.json`` records the
configuration the directory was written with; another configuration is refused (naming
what differs) unless ``fresh``.

Verdicts: ``pass`` / ``fail`` for claims, ``erratum`` for a confirmed error of the paper,
``info`` for a figure without a criterion, ``error`` for a check that crashed (a bug of
ours, never a verdict on the paper).
"""

from __future__ import annotations

import importlib
import json
import os
import platform
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import pandas as pd

from paper_checks._figures import Figures
from paper_checks._framework import CheckResult, Claim, Context, models_fingerprint
from tavc_sched._errors import ModelError
from tavc_sched._io import OutputError, writing

__all__ = ["CHECKS", "check_names", "select_checks", "run_checks", "summary_frame",
           "claims_text", "tally", "write_report", "open_output", "SUMMARY_SENTENCES"]

#: Check modules in report order.
CHECKS = (
    "check_theorem1",
    "check_calibration",
    "check_table1",
    "check_table2",
    "check_table3",
    "check_table4",
    "check_learning",
    "check_replication",
    "check_baselines",
    "check_predictions",
    "check_tables5_6",
    "check_slots",
    "check_backends",
    "check_errata",
)

#: The configuration file of an output directory.
CONFIG = "reproduce.json"


def check_names() -> list[str]:
    """The names the report uses for the checks (``theorem1``, ``table1``, ...).

    Examples
    --------
    >>> check_names()[:3]
    ['theorem1', 'calibration', 'table1']
    """
    return [c.removeprefix("check_") for c in CHECKS]


#: Checks a run on the queueing backend leaves out unless ``--only`` names them: the
#: backends check runs the spatial backend (six 10-h trials, about 20 s of a minute's
#: budget), which ``tavc reproduce`` runs only when asked (``--backend spatial``, where
#: this check's other backend is the cheap queueing one, or ``--only backends``).
SPATIAL_ONLY = ("check_backends",)


def select_checks(only: Sequence[str] | None, backend: str = "queueing") -> list[str]:
    """The check modules to run: all (see :data:`SPATIAL_ONLY`), or those named in
    ``only`` (report names).

    Examples
    --------
    >>> select_checks(["table1", "check_errata"])
    ['check_table1', 'check_errata']
    >>> "check_backends" in select_checks(None), "check_backends" in select_checks(None, "spatial")
    (False, True)
    """
    if not only:
        return [c for c in CHECKS if backend == "spatial" or c not in SPATIAL_ONLY]
    names = check_names()
    unknown = [n for n in only if n.removeprefix("check_") not in names]
    if unknown:
        raise ModelError(f"unknown check {unknown[0]!r}; expected one of {', '.join(names)}",
                         key="--only")
    wanted = {n.removeprefix("check_") for n in only}
    return [c for c in CHECKS if c.removeprefix("check_") in wanted]


def open_output(ctx: Context, *, fresh: bool) -> None:
    """Create ``ctx.out`` or check that it holds a reproduce of the same configuration.

    The directory is held for the rest of this process's run
    (:func:`~tavc_sched._outlock.hold_directory`): a second ``tavc reproduce`` with the same
    ``--out`` fails at once (exit 2) instead of doing all the work again beside this one.
    """
    from tavc_sched._outlock import hold_directory

    hold_directory(ctx.out, "tavc reproduce")
    path = ctx.out / CONFIG
    config = {k: v for k, v in ctx.settings().items()}
    if path.is_file() and not fresh:
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise ModelError(f"not valid JSON ({exc}); use --fresh to start over",
                             file=str(path)) from None
        differ = sorted(k for k in set(old) | set(config) if old.get(k) != config.get(k))
        if differ:
            raise ModelError(
                "this directory holds a reproduce with another configuration ("
                + "; ".join(f"{k}: {old.get(k)!r} there, {config.get(k)!r} now" for k in differ)
                + "); use another --out, or --fresh to replace it", file=str(path))
    with writing(path):
        ctx.out.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{CONFIG}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(config, indent=1, sort_keys=True), encoding="utf-8")
        tmp.replace(path)


#: Checks that share no simulation with the others while they run (Table 4's
#: heterogeneous experiment is its own; the rest simulate nothing stored): when a run
#: has several workers and other checks to run too, they run one after another in a
#: worker, beside those (see :func:`run_checks`). Table 4 first: it is the longest.
INDEPENDENT = ("check_table4", "check_theorem1", "check_calibration", "check_tables5_6",
               "check_slots", "check_errata")

#: A check that reads what an independent check simulates waits until the worker is
#: done, then finds it in the trial store (the baselines read Table 4's random runs).
WAITS_FOR = {"check_baselines": ("check_table4",)}


def _run_one(ctx: Context, name: str) -> CheckResult:
    """Run check module ``name`` and store its result; a check that raises is reported
    with verdict ``error`` and its traceback as a note (the others still run)."""
    module = importlib.import_module(f"paper_checks.{name}")
    start = time.perf_counter()
    try:
        result = module.run(ctx)
    except (KeyboardInterrupt, OutputError):
        # A file that cannot be written stops the run (exit 2, naming it): the disk is
        # full for every check, and what was written is kept for the rerun.
        raise
    except Exception as exc:  # a broken check is reported, not fatal for the others
        return CheckResult(
            name=module.NAME, title=module.TITLE,
            claims=[Claim(module.TITLE, "the check runs", "-", f"error: {exc}",
                          "no exception", "error")],
            notes=[traceback.format_exc()], runtime_s=time.perf_counter() - start,
            settings=ctx.settings())
    # Stored (which marks the check done for a resumed run) once its figures are on disk.
    ctx.figures.when_drawn(lambda: result.save(ctx.out / "checks" / module.NAME))
    return result


def _run_in_worker(ctx: Context, names: Sequence[str]) -> list[CheckResult]:
    """:func:`_run_one` for each of ``names`` in turn, in a worker process (each result
    stored as it finishes, so an interrupted run keeps the finished ones)."""
    import matplotlib

    matplotlib.use("Agg")
    return [_run_one(ctx, name) for name in names]


def _stored(ctx: Context, name: str, fresh: bool) -> CheckResult | None:
    store = ctx.out / "checks" / name.removeprefix("check_")
    if fresh or not (store / "result.json").exists():
        return None
    result = CheckResult.load(store)
    return result if result.settings == ctx.settings() else None


def _ended(result: CheckResult) -> str:
    return (f"[{result.name}] {len(result.claims)} claims, {len(result.failed)} failed, "
            f"{result.runtime_s:.1f} s")


def run_checks(ctx: Context, names: Sequence[str], *, fresh: bool = False,
               log: Callable[[str], None] = print) -> list[CheckResult]:
    """Run (or load) the named check modules and return their results, in ``names`` order.

    A check that raises is reported with verdict ``error`` (and its traceback as a
    note), not ``fail``: the others still run. With more than one worker (``ctx.jobs``)
    and checks of both kinds to run, the :data:`INDEPENDENT` ones run in one worker of
    the run's shared pool while this process runs the others, whose trials take the
    remaining workers: a core that would wait for this process's analysis works on them.
    Their numbers do not depend on where they run (each check seeds its own streams).
    If the worker is lost (a check here stopped the shared pool, which ends it too), the
    checks it had not finished run here.
    """
    from tavc_sched.simulation.batch.runner import _jobs, shared_executor

    results: dict[str, CheckResult] = {}
    for name in names:
        stored = _stored(ctx, name, fresh)
        if stored is not None:
            log(f"[{stored.name}] stored result ({stored.runtime_s:.1f} s when run)")
            results[name] = stored
    pending = [n for n in names if n not in results]
    aside = [n for n in pending if n in INDEPENDENT]
    if not aside or len(aside) == len(pending) or _jobs(ctx.jobs) < 2:
        aside = []
    worker = _Aside(ctx, aside, shared_executor(ctx.jobs) if aside else None, results, log)
    if _jobs(ctx.jobs) >= 2 and pending:
        # A worker draws the figures while this process goes on with the checks.
        # Held until the worker running the independent checks is free: another worker
        # would take a core from those checks.
        ctx.shared("figures", lambda: Figures(shared_executor(ctx.jobs), ready=worker.idle))
    try:
        worker.start()
        for name in pending:
            if name in aside:
                continue
            if set(WAITS_FOR.get(name, ())) & set(aside):
                worker.collect()
            results[name] = _run_here(ctx, name, log)
        worker.collect()
        ctx.figures.settle()
    except BaseException as exc:
        worker.abandon()
        if isinstance(exc, KeyboardInterrupt):
            ctx.figures.rescue()  # every check reported finished is stored
        raise
    return [results[n] for n in names]


def _run_here(ctx: Context, name: str, log: Callable[[str], None]) -> CheckResult:
    module = importlib.import_module(f"paper_checks.{name}")
    log(f"[{module.NAME}] {module.TITLE} ...")
    result = _run_one(ctx, name)
    log(_ended(result))
    return result


class _Aside:
    """The checks :func:`run_checks` runs in a worker: started, collected, or abandoned."""

    def __init__(self, ctx: Context, names: Sequence[str], pool: Any,
                 results: dict[str, CheckResult], log: Callable[[str], None]) -> None:
        self.ctx, self.names, self.pool, self.results, self.log = ctx, list(names), pool, results, log
        self.future: Any = None
        self.pending = bool(self.names)  # submitted (or being submitted), not collected
        self.since = 0.0  # when the worker was handed its checks

    def start(self) -> None:
        if not self.pending:
            return
        # One process, its trials in it (jobs=1): the pool's other workers stay free for
        # this process's trials.
        self.since = time.time()
        self.future = self.pool.submit(_run_in_worker, replace(self.ctx, _cache={}, jobs=1),
                                       self.names)
        self.log(f"[{', '.join(n.removeprefix('check_') for n in self.names)}] running in a "
                 "worker ...")

    def idle(self) -> bool:
        """Whether the worker has no checks of this run left to finish."""
        return self.future is None or self.future.done()

    def collect(self) -> None:
        """Wait for the worker's results; if the worker was lost, finish its checks here
        (those it stored are loaded)."""
        if not self.pending:
            return
        try:
            done = _result(self.future)
        except Exception:  # BrokenProcessPool: a check here stopped the shared pool
            done = [self._finished(name) or _run_here(self.ctx, name, self.log)
                    for name in self.names]
        else:
            for result in done:
                self.log(_ended(result))
        self.pending = False
        self.results.update(zip(self.names, done, strict=True))

    def _finished(self, name: str) -> CheckResult | None:
        """The result the lost worker stored for ``name`` (``None``: it did not get there;
        a result stored before it started, which ``--fresh`` set aside, does not count)."""
        path = self.ctx.out / "checks" / name.removeprefix("check_") / "result.json"
        if not path.is_file() or path.stat().st_mtime < self.since:
            return None
        return _stored(self.ctx, name, False)

    def abandon(self) -> None:
        """Stop the worker (interrupted or failed: its checks would run on for nobody)."""
        if not self.pending:
            return
        from tavc_sched.simulation.batch._interrupt import sigint_ignored
        from tavc_sched.simulation.batch.runner import _abandon

        self.pending = False
        with sigint_ignored():  # a second Ctrl-C must not cut the clean-up short
            # Also when the future was never handed back: a Ctrl-C held back while the
            # submission ran is raised as it ends, after the work was queued.
            _abandon(self.pool, set() if self.future is None else {self.future})


def _result(future: Any) -> Any:
    """The future's result, waited for in short steps that a Ctrl-C may end between
    (:func:`~tavc_sched.simulation.batch._interrupt.sigint_deferred`)."""
    from concurrent.futures import wait

    from tavc_sched.simulation.batch._interrupt import sigint_deferred
    from tavc_sched.simulation.batch.runner import _POLL_S

    with sigint_deferred() as ctrl_c:
        while not future.done():
            wait([future], timeout=_POLL_S)
            ctrl_c.check()
    return future.result()


def summary_frame(results: Sequence[CheckResult]) -> pd.DataFrame:
    """One row per claim over all checks."""
    rows = []
    for r in results:
        for c in r.claims:
            rows.append({
                "check": r.name, "source": c.source, "claim": c.statement, "paper": c.paper,
                "ours": c.ours, "criterion": c.criterion,
                "verdict": c.verdict + ("" if c.must_hold or c.verdict != "fail"
                                        else " (not required)"),
            })
    return pd.DataFrame(rows, columns=["check", "source", "claim", "paper", "ours", "criterion",
                                       "verdict"])


def claims_text(results: Sequence[CheckResult], width: int = 100) -> str:
    """The claims for a terminal: a heading per check, one wrapped entry per claim.

    Every line fits in ``width`` columns; the paper's figure, ours and the criterion
    are in the report, not here.

    Examples
    --------
    >>> r = CheckResult("table1", "Table 1", [Claim("Table 1", "3:3 is the modal state "
    ...     "of the six learning robots over the stable period", "-", "-", "-", "pass")])
    >>> print(claims_text([r], width=40))
    Table 1
      pass     Table 1: 3:3 is the modal
               state of the six learning
               robots over the stable period
    """
    import textwrap

    lines: list[str] = []
    for r in results:
        lines.append(r.title)
        for c in r.claims:
            verdict = c.verdict + ("" if c.must_hold or c.verdict != "fail" else "*")
            lines += textwrap.wrap(f"{c.source}: {c.statement}", width=max(20, width),
                                   initial_indent=f"  {verdict:<8} ",
                                   subsequent_indent=" " * 11, break_long_words=True)
    if any(c.verdict == "fail" and not c.must_hold for r in results for c in r.claims):
        lines.append("(fail* = fails, but not a claim of the paper: the working set, "
                     "cross-checks)")
    return "\n".join(lines)


def tally(results: Sequence[CheckResult]) -> dict[str, int]:
    """Claims per verdict (``fail`` counts required claims; ``fail (not required)`` apart).

    Examples
    --------
    >>> r = CheckResult("x", "X", [Claim("s", "a", "-", "-", "-", "pass"),
    ...                            Claim("s", "b", "-", "-", "-", "fail", must_hold=False)])
    >>> tally([r])
    {'pass': 1, 'fail': 0, 'fail (not required)': 1, 'erratum': 0, 'info': 0, 'error': 0}
    """
    out = {"pass": 0, "fail": 0, "fail (not required)": 0, "erratum": 0, "info": 0, "error": 0}
    for r in results:
        for c in r.claims:
            key = "fail (not required)" if c.verdict == "fail" and not c.must_hold else c.verdict
            out[key] += 1
    return out


def _md_table(frame: pd.DataFrame) -> str:
    cols = list(frame.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in frame.iterrows():
        cells = [_cell(v) for v in row]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _read_back(path: Path) -> pd.DataFrame:
    """A table as the report prints it: read from its CSV (an empty one has no rows)."""
    try:
        return pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


def _cell(v: Any) -> str:
    if v is None or (isinstance(v, float) and v != v):
        return ""  # one way to print a missing value, whether NaN, None or empty
    if isinstance(v, float):
        v = f"{v:.4g}"
    return str(v).replace("|", "\\|").replace("\n", " ")


def _anchor(title: str) -> str:
    """The GitHub-style anchor of a Markdown heading."""
    keep = "".join(ch for ch in title.lower() if ch.isalnum() or ch in " -_")
    return keep.replace(" ", "-")


def _header(ctx: Context, results: Sequence[CheckResult], total_s: float) -> list[str]:
    import tavc_sched
    from tavc_sched._provenance import git_revision

    rev, changed = git_revision()  # the trial manifests' definition (tracked files only)
    commit = rev or "none"
    dirty = " (with uncommitted changes)" if changed else ""
    seeds = ("the scenarios' own seeds (models/scenarios/*.toml: 20040501-20040510)"
             if ctx.run_seed is None else f"--seed {ctx.run_seed} (every run's root [seed, scenario seed])")
    times = ", ".join(f"{r.name} {r.runtime_s:.1f} s" for r in results)
    return [
        f"tavc-sched {tavc_sched.__version__}, git commit {commit}{dirty}; Python "
        f"{platform.python_version()} on {platform.platform()}, {os.cpu_count()} cores.",
        f"Backend `{ctx.backend}`; "
        f"{'quick run (fewer, shorter trials)' if ctx.quick else 'the paper trial counts and durations'}; "
        f"seeds: {seeds}; deterministic checks: seed {ctx.seed}; models {models_fingerprint()}.",
        f"Total run time {total_s:.0f} s (checks loaded from an earlier run count their time "
        f"then). Per check: {times}.",
    ]


#: One sentence per table: what the printed algorithm reproduces, what only the working set
#: does. Filled in from the verdicts (``{paper}`` / ``{working}``).
SUMMARY_SENTENCES = {
    "Table 1": "Table 1 (base, six robots)",
    "Table 2": "Table 2 (vacancy after a high-circuit breakdown)",
    "Table 3": "Table 3 (no vacancy after a low-circuit breakdown)",
    "Table 4": "Table 4 (heterogeneous robots, softmax)",
}


def _table_sentences(results: Sequence[CheckResult]) -> list[str]:
    """Per table: what holds at the paper's 10 h, at paper-horizon's H, under the working
    set (each on its seed sets), and the learning curve's onsets."""
    lines = []
    claims = [c for r in results for c in r.claims]
    notes = [n for r in results for n in r.notes]
    for table, label in SUMMARY_SENTENCES.items():
        judged = _judged(c for c in claims if c.source == table)
        paper = [c for c in judged if c.must_hold]
        stricter = [c for c in judged if not c.must_hold]
        if not judged:
            continue
        held = sum(c.verdict == "pass" for c in paper)
        text = (f"- **{label}**: at the paper's 10 h with its parameters {held} of {len(paper)} "
                f"required claims hold{_which_fail(paper)}.")
        if stricter:
            text += (f" Of the criteria the paper's own figures fail (not required), "
                     f"{sum(c.verdict == 'pass' for c in stricter)} of {len(stricter)} hold.")
        own = next((n for n in notes if n.startswith(f"{table}: criterion run on the paper's")),
                   None)
        if own is not None:
            text += " " + _sentence(own.removeprefix(f"{table}: "))
        for start in ("the predicted state", "§7.2's argument"):
            line = next((n for n in notes if n.startswith(f"{table}: {start}")), None)
            if line is not None:
                text += " " + _sentence(line.removeprefix(f"{table}: "))
        for name, what in (("paper-horizon", _horizon_text()), ("working", "the working set")):
            by_seeds = {}
            for c in claims:
                prefix = f"{table} [{name}, "
                if c.source.startswith(prefix) and c.verdict in ("pass", "fail"):
                    by_seeds.setdefault(c.source[len(prefix):-1], []).append(c)
            if by_seeds:
                parts = [f"{sum(c.verdict == 'pass' for c in cs)} of {len(cs)} on "
                         f"{'' if seeds.startswith('seed set') else 'the '}{seeds}"
                         f"{_which_fail(cs)}" for seeds, cs in by_seeds.items()]
                text += f" With {what}: " + "; ".join(parts) + "."
        onsets = [c for c in claims if c.source == f"{table} [learning curve]"]
        if onsets:
            from paper_checks._experiments import ONSET_SUFFIX

            text += " Learning curve (paper's parameters): " + "; ".join(
                # A claim's name can hold a colon ("3:3 share above random").
                f"{c.statement.removesuffix(ONSET_SUFFIX)} {c.ours.split(' (')[0]}"
                for c in onsets) + "."
        lines.append(text)
    return lines


def _sentence(text: str) -> str:
    """``text`` as a sentence: its first letter upper case, one full stop at the end."""
    return text[:1].upper() + text[1:].rstrip(".") + "."


def _judged(claims: Any) -> list[Claim]:
    return [c for c in claims if c.verdict in ("pass", "fail")]


def _horizon_text() -> str:
    """``paper-horizon (the paper's learners trained H = 75 h)``, read from the file."""
    try:
        from tavc_sched.simulation.experiments.running import parameter_overrides

        h = parameter_overrides("paper-horizon")["horizon"].get("epsilon")
    except Exception:  # no file: the set is not reported anyway
        h = None
    return "paper-horizon" + (f" (the paper's learners trained H = {h:g} h)" if h else "")


def _which_fail(claims: Sequence[Claim]) -> str:
    failed = [c.statement for c in claims if c.verdict == "fail"]
    return f" (not: {'; '.join(failed)})" if failed else ""


def write_report(ctx: Context, results: Sequence[CheckResult], *, total_s: float = 0.0,
                 left_out: Sequence[str] = (), not_run: Sequence[str] = (),
                 earlier: Sequence[str] = ()) -> Path:
    """Write ``report.md`` (header, tally, what fails and why, one section per check) and
    the CSVs behind it; ``left_out`` names the checks a default run did not run,
    ``not_run`` those a ``--only`` run neither ran nor found a result of, ``earlier``
    those whose result it took from an earlier run in the same directory."""
    data_dir = ctx.out / "data"
    data_dir.mkdir(parents=True, exist_ok=True)
    counts = tally(results)
    from tavc_sched.simulation.analysis.stats import PAIRED_TEST

    summary = summary_frame(results)
    with writing(data_dir / "summary.csv"):
        summary.to_csv(data_dir / "summary.csv", index=False)
    parts = ["# tavc-sched: the paper's claims, reproduced", "", *_header(ctx, results, total_s), "",
             "**Tally:** " + ", ".join(f"{n} {k}" for k, n in counts.items()) + ".", "",
             *([f"Not run: {', '.join(f'`{n}`' for n in left_out)} (it runs the spatial "
                "backend, which `tavc reproduce` runs only when asked: `--backend spatial`, "
                "or `--only " + " ".join(left_out) + "`).", ""] if left_out else []),
             *([f"Not run (`--only` named other checks, and this directory holds no result "
                f"of theirs): {', '.join(f'`{n}`' for n in not_run)}.", ""] if not_run else []),
             *([f"From an earlier run in this directory (`--only` did not name them): "
                f"{', '.join(f'`{n}`' for n in earlier)}.", ""] if earlier else []),
             "Verdicts: `pass`/`fail` for claims the paper makes, `erratum` for a confirmed error "
             "of the paper, `info` for a figure reported without a criterion, `error` for a check "
             "that crashed (a bug of ours). A claim about the learners passes only if the learning "
             "run also differs from its frozen twin (same seeds, learning rate 0) in the claimed "
             f"direction at 90 % ({PAIRED_TEST}, one-sided: learning > frozen).", "",
             "## What the algorithm reproduces, table by table", "", *_table_sentences(results), "",
             "## What does not come out, and why", ""]
    failed = [(r, c) for r in results for c in r.claims if c.verdict in ("fail", "error")]
    required = [(r, c) for r, c in failed if c.must_hold or c.verdict == "error"]
    optional = [(r, c) for r, c in failed if (r, c) not in required]
    if not failed:
        parts.append("Every claim holds.")
    for r, c in required:
        why = "the check crashed" if c.verdict == "error" else f"ours: {c.ours}"
        parts.append(f"- {c.source}: {c.statement} -- {why}; see [{r.title}](#{_anchor(r.title)}).")
    if optional:
        parts += ["", "Not required (other parameter sets, cross-checks, and criteria the "
                  "paper's own figures fail), failing:", ""]
        parts += [f"- {c.source}: {c.statement} -- ours: {c.ours}; see "
                  f"[{r.title}](#{_anchor(r.title)})." for r, c in optional]
    # The paper's figure, ours and the criterion are long: they are in each check's section.
    parts += ["", "## Summary", "", "One row per claim; each check's section below gives the "
              "paper's figure, ours and the criterion.", "",
              _md_table(summary[["check", "source", "claim", "verdict"]]) if len(summary)
              else "(no claims)"]
    for r in results:
        parts += ["", f"## {r.title}", "", f"Check `{r.name}`, {r.runtime_s:.1f} s.", ""]
        # The row's source names its run (the parameter set and seed set, or "paper's own
        # numbers"): the same claim appears once per run.
        claims = pd.DataFrame([{"source": c.source, "claim": c.statement, "paper": c.paper,
                                "ours": c.ours, "criterion": c.criterion,
                                "verdict": c.verdict} for c in r.claims])
        if len(claims):
            parts.append(_md_table(claims))
        for key, frame in r.tables.items():
            path = data_dir / f"{r.name}__{key}.csv"
            with writing(path):
                frame.to_csv(path, index=False)
            # Rendered from the CSV just written: a check run now and one loaded from an
            # earlier run (its tables read back from CSV) print the same cells.
            parts += ["", f"**{key}**", "", _md_table(_read_back(path))]
        for caption, path in r.figures.items():
            parts += ["", f"![{caption}]({_relative(ctx, path)})", "", f"*{caption}*"]
        for note in r.notes:
            parts += ["", "> " + note.replace("\n", "\n> ")]
    report = ctx.out / "report.md"
    tmp = report.with_suffix(".md.tmp")
    with writing(report):
        tmp.write_text("\n".join(parts) + "\n", encoding="utf-8")
        tmp.replace(report)
    return report


def _relative(ctx: Context, path: str) -> str:
    for base in (ctx.out.resolve(), Path.cwd() / ctx.out):
        try:
            return Path(path).resolve().relative_to(base).as_posix()
        except ValueError:
            continue
    return Path(path).as_posix()


def reproduce(ctx: Context, *, only: Sequence[str] | None = None, fresh: bool = False,
              log: Callable[[str], None] | None = None) -> tuple[list[CheckResult], Path, float]:
    """Run every selected check (resuming), write the report; return results, report, seconds."""
    log = log or (lambda s: print(s, file=sys.stderr))
    names = select_checks(only, ctx.backend)
    open_output(ctx, fresh=fresh)
    start = time.perf_counter()
    results = run_checks(ctx, names, fresh=fresh, log=log)
    total = time.perf_counter() - start
    if not only:
        left_out = [c.removeprefix("check_") for c in CHECKS if c not in names]
        return results, write_report(ctx, results, total_s=total, left_out=left_out), total
    # --only updates the checks it names; the report keeps every other check this
    # directory holds a result of (from an earlier run), and names those it has none of.
    ran = dict(zip(names, results, strict=True))
    earlier = {c: _stored(ctx, c, False) for c in CHECKS if c not in ran}
    report_results = [ran.get(c) or earlier.get(c) for c in CHECKS]
    report_results = [r for r in report_results if r is not None]
    kept = [c.removeprefix("check_") for c, r in earlier.items() if r is not None]
    missing = [c.removeprefix("check_") for c, r in earlier.items() if r is None]
    report = write_report(ctx, report_results, total_s=total, not_run=missing, earlier=kept)
    return results, report, total
