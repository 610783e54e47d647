"""Shared machinery of the checks of Tables 1-4: run the experiments once, compare.

The experiments run once per ``tavc reproduce`` (shared through the context) and their
trials are stored under ``DIR/trials/<backend>/``, so an interrupted run resumes trial by
trial. ``--quick`` uses fewer and shorter trials; the verdicts then carry less power and
the report says so.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence, Set
from pathlib import Path

import numpy as np
import pandas as pd

from paper_checks import paper_data as P
from paper_checks._framework import CheckResult, Claim, Context, models_fingerprint
from tavc_sched.simulation.analysis.metrics import total_variation

#: ``--quick``: trials per run and hours per trial (convergence scales in proportion).
QUICK_TRIALS = 5
QUICK_HOURS = {"base": 4.0, "vacancy": 4.0, "no-vacancy": 4.0, "hand-coded": 4.0, "heterogeneous": 8.0}

#: Further validation seed sets (``--seed N``) a table check reruns besides the scenarios'
#: own. None by default: ``tavc reproduce`` stays within its minute, the paper-horizon
#: set's validation on the sets 1-5 is recorded in its file
#: (``python -m paper_checks.horizon --validate``) and shown as recorded, and
#: ``tavc reproduce --seed N`` reruns every check on set N.
FRESH_SEEDS: tuple[int, ...] = ()


def trials_dir(ctx: Context, backend: str, *, cross: bool = False) -> Path:
    """Where the trials of ``backend`` are stored: ``DIR/trials/<backend>/<kind>-<fp>``.

    ``kind`` is ``quick`` or ``full`` for the reproduce run's own experiments and
    ``cross-quick`` or ``cross`` for the other backend's base run of the backends check,
    which has other trial counts and hours and so needs a directory of its own (a trial
    store refuses to resume a different run).

    Examples
    --------
    >>> from pathlib import Path
    >>> ctx = Context(out=Path("D"), quick=True)
    >>> [trials_dir(ctx, "spatial", cross=c).parent.as_posix() for c in (False, True)]
    ['D/trials/spatial', 'D/trials/spatial']
    >>> [trials_dir(ctx, "spatial", cross=c).name.rsplit("-", 1)[0] for c in (False, True)]
    ['quick', 'cross-quick']
    """
    mode = "quick" if ctx.quick else "full"
    if cross:
        mode = "cross-quick" if ctx.quick else "cross"
    return ctx.out / "trials" / backend / f"{mode}-{models_fingerprint()}"


def experiment(ctx: Context, name: str, parameters: str = "paper", seed: int | None = None):
    """The :class:`~tavc_sched.simulation.experiments.running.ExperimentResult` of ``name``.

    ``parameters`` and ``seed`` as in :func:`~tavc_sched.simulation.experiments.running.run_experiment`;
    ``seed=None`` uses the scenarios' own seeds, offset by the reproduce run's ``--seed``.
    """
    from tavc_sched.simulation.experiments.running import run_experiment

    cache = ctx.shared("experiment-cache", dict)
    if seed is None:
        seed = ctx.run_seed

    def make():
        # Figures, traversal times and Eq. 9 are reported for the paper's parameters;
        # the other sets need their claims and census only.
        options = {"backend": ctx.backend, "jobs": ctx.jobs, "progress": not ctx.quiet,
                   "cache": cache, "out": trials_dir(ctx, ctx.backend),
                   "parameters": parameters, "seed": seed,
                   "lean": parameters != "paper", "census": True}
        if ctx.quick:
            # A set's training horizon keeps its ratio to the paper's length.
            scale = 1.0 if isinstance(parameters, dict) else _horizon_ratio(parameters, name)
            options.update(trials=QUICK_TRIALS, hours=QUICK_HOURS[name] * scale)
        return run_experiment(name, **options)

    return ctx.shared(f"experiment:{name}:{parameters}:{seed}", make)


def _horizon_ratio(parameters: str, name: str) -> float:
    """H / the paper's trial length for set ``parameters`` on experiment ``name`` (1: none).

    Examples
    --------
    >>> _horizon_ratio("paper", "base")
    1.0
    """
    from tavc_sched.simulation.experiments.running import (
        EXPERIMENTS,
        _load,
        parameter_overrides,
    )

    spec = EXPERIMENTS[name]
    if not spec.run(spec.main).learns:
        return 1.0
    scenario = _load(spec, spec.main, {})
    h = parameter_overrides(parameters)["horizon"].get(scenario.learner.selection)
    return 1.0 if h is None else float(h) / float(scenario.hours)


def parameter_sets(ctx: Context, extra_seeds: Sequence[int] = (),
                   sets: Sequence[str] = ("paper-horizon", "working"), *,
                   calibration: bool = False, selection: str | None = None,
                   ) -> list[tuple[str, str, int | None]]:
    """The (label, parameter set, seed) triples a table check reports.

    Always the paper's parameters on the run's seeds; for each of ``sets`` whose file
    exists in ``models/parameters/``, also that set on the same (validation) seeds, which
    its selection never saw, with ``calibration`` on the calibration seeds it was
    selected on, and on each of ``extra_seeds`` (further validation sets). With the
    learners' ``selection`` rule given, a set that defines those learners exactly as an
    earlier one does (the same overrides and horizon) is left out: its runs would be the
    same (see :func:`same_sets`).
    """
    from tavc_sched.simulation.experiments.running import PARAMETERS_DIR
    from tavc_sched.simulation.scenario import read_toml

    out = [("paper", "paper", None)]
    kept: list[str] = ["paper"]
    for name in sets:
        path = PARAMETERS_DIR / f"{name}.toml"
        if not path.is_file():
            continue
        if selection is not None and any(same_sets(name, k, selection) for k in kept):
            continue
        kept.append(name)
        out.append((f"{name}, scenarios' seeds", name, None))
        if calibration and "calibration_seed" in read_toml(path).get("parameters", {}):
            cal = int(read_toml(path)["parameters"]["calibration_seed"])
            out.append((f"{name}, calibration seeds", name, cal))
        out += [(f"{name}, seed set {s} (--seed {s})", name, s) for s in extra_seeds]
    return out


#: What the seed-set labels of the rows mean (each table check notes it).
SEED_LABELS = ("Seed sets of the rows: 'scenarios' seeds' are the scenario files' own seeds, "
               "which no parameter set was chosen on; 'calibration seeds' the set a parameter "
               "set was chosen on (20261216); 'seed set N (--seed N)' the runs of "
               "tavc experiment NAME --seed N, further sets no choice saw.")


def label_suffix(label: str) -> str:
    """The table-name suffix of a row label (``__working_seed_set_1``).

    Examples
    --------
    >>> label_suffix("working, seed set 1 (--seed 1)"), label_suffix("paper-horizon, scenarios' seeds")
    ('__working_seed_set_1', '__paper-horizon_scenarios_seeds')
    """
    import re

    words = re.sub(r"\(.*?\)", "", label).replace("'", "")
    return "__" + re.sub(r"[^A-Za-z0-9-]+", "_", words).strip("_")


def same_sets(a: str, b: str, selection: str) -> bool:
    """Whether sets ``a`` and ``b`` define the learners of ``selection`` alike.

    Examples
    --------
    >>> same_sets("paper", "paper", "epsilon")
    True
    """
    from tavc_sched.simulation.experiments.running import parameter_overrides

    pa, pb = parameter_overrides(a), parameter_overrides(b)
    return (pa[selection] == pb[selection]
            and pa["horizon"].get(selection) == pb["horizon"].get(selection))


def recorded_validation(source: str, experiment_name: str) -> list[Claim]:
    """The paper-horizon set's recorded validation on seed sets 1-5 (info rows).

    ``python -m paper_checks.horizon --validate --write FILE`` ran them; the rows say so.
    One row per learner claim: on how many seed sets it holds, and which fail.
    """
    from tavc_sched.simulation.experiments.running import PARAMETERS_DIR
    from tavc_sched.simulation.scenario import read_toml

    path = PARAMETERS_DIR / "paper-horizon.toml"
    if not path.is_file():
        return []
    record = read_toml(path).get("parameters", {}).get("validation", [])
    rows = [r for r in record if r.get("experiment") == experiment_name]
    claims = []
    for claim in dict.fromkeys(r["claim"] for r in rows):
        these = [r for r in rows if r["claim"] == claim]
        held = [str(r["seed_set"]) for r in these if r["holds"]]
        failed = [f"{r['seed_set']} (p = {r.get('p', float('nan')):.3g})" for r in these
                  if not r["holds"]]
        ours = f"holds on {len(held)} of {len(these)} seed sets" + (
            f"; fails on {', '.join(failed)}" if failed else "")
        claims.append(Claim(f"{source} [paper-horizon, recorded validation]", claim,
                            "holds on seed sets the choice never saw", ours,
                            "recorded by python -m paper_checks.horizon --validate (not rerun "
                            "here; tavc reproduce --seed N reruns set N)", "info",
                            must_hold=False))
    return claims


def curve_horizons(ctx: Context, name: str) -> tuple[float, ...]:
    """The horizons of a table's learning curve in this reproduce run.

    The curve's defaults (10-100 h) plus the paper-horizon set's H for these learners;
    with ``--quick``, the quick run's hours, doubled and quadrupled.

    Examples
    --------
    >>> from pathlib import Path
    >>> curve_horizons(Context(out=Path("D"), quick=True), "base")
    (4.0, 8.0, 16.0)
    """
    if ctx.quick:
        h = QUICK_HOURS[name]
        return (h, 2 * h, 4 * h)
    from tavc_sched.simulation.experiments.curves import DEFAULT_HORIZONS
    from tavc_sched.simulation.experiments.running import (
        EXPERIMENTS,
        _load,
        parameter_overrides,
    )

    spec = EXPERIMENTS[name]
    scenario = _load(spec, spec.main, {})
    extra = {float(scenario.hours)}
    try:
        horizon = parameter_overrides("paper-horizon")["horizon"]
    except Exception:  # no paper-horizon file: the defaults only
        horizon = {}
    if scenario.learner.selection in horizon:
        extra.add(float(horizon[scenario.learner.selection]))
    return tuple(sorted({*DEFAULT_HORIZONS, *extra}))


def curve(ctx: Context, name: str):
    """The learning curve of experiment ``name``: the paper's parameters, the run's seeds.

    Shared through the context (the curves of Tables 2 and 3 have runs in common) and
    stored under ``DIR/trials/<backend>/<mode>/curves/<name>`` (resumable).
    """
    from tavc_sched.simulation.experiments.curves import learning_curve

    cache = ctx.shared("experiment-cache", dict)

    def make():
        options = {"backend": ctx.backend, "jobs": ctx.jobs, "progress": not ctx.quiet,
                   "cache": cache, "seed": ctx.run_seed,
                   "out": trials_dir(ctx, ctx.backend) / "curves" / name,
                   "horizons": curve_horizons(ctx, name)}
        if ctx.quick:
            options["trials"] = QUICK_TRIALS
        return learning_curve(name, **options)

    return ctx.shared(f"curve:{name}", make)


#: How a curve's onset row names its claim (``<claim><ONSET_SUFFIX>``).
ONSET_SUFFIX = ": onset over training time"


def curve_claims(source: str, c) -> list[Claim]:
    """The curve's findings as report rows: each learner claim's onset (info)."""
    rows = []
    learner = c.claims[c.claims["learning_effect"].map(lambda v: v is not None and not pd.isna(v))]
    table = c.onset[c.onset["claim"].isin(set(learner["claim"]))]
    for row in table.itertuples(index=False):
        onset = ("does not hold at the longest horizon" if pd.isna(row.onset_h)
                 else f"holds from {row.onset_h:g} h on")
        held = ", ".join(f"{h:g}" for h in row.holds_at_h) or "none"
        rows.append(Claim(f"{source} [learning curve]", f"{row.claim}{ONSET_SUFFIX}",
                          "the paper trains 10 h", f"{onset} (holds at: {held} h)",
                          "reported, no criterion (onset: holds at H and every longer horizon)",
                          "info", must_hold=False))
    return rows


def learning_note() -> str:
    """The criterion every claim about the learners is judged by (stated before the numbers)."""
    from tavc_sched.simulation.experiments.running import LEARNING_CRITERION

    return ("Criterion for claims about the learners: the paper's criterion " + LEARNING_CRITERION
            + ". The frozen twin runs the same scenario with the same seeds and learning rate "
            "0 (its Q-tables keep their random initial values; selection is unchanged), so "
            "whatever it also shows is not caused by learning.")


def side_by_side(result, run: str, paper: Mapping[str, list], prefix: str) -> pd.DataFrame:
    """Paper mean/s.d. beside ours for one run, state by state."""
    ours = result.run_table(run).set_index("state")
    states = paper["states"]
    frame = pd.DataFrame({"state": states})
    frame[f"paper_{prefix}_mean"] = paper[f"{prefix}_mu"]
    if f"{prefix}_sd" in paper:
        frame[f"paper_{prefix}_sd"] = paper[f"{prefix}_sd"]
    frame[f"ours_{prefix}_mean"] = [float(ours["mean"].get(s, 0.0)) for s in states]
    frame[f"ours_{prefix}_sd"] = [float(ours["sd"].get(s, 0.0)) for s in states]
    return frame


def tv_claim(source: str, what: str, frame: pd.DataFrame, prefix: str) -> Claim:
    paper = dict(zip(frame.state, frame[f"paper_{prefix}_mean"], strict=True))
    ours = dict(zip(frame.state, frame[f"ours_{prefix}_mean"], strict=True))
    tv = total_variation(paper, ours)
    return Claim(source, f"{what}: distance between the paper's distribution and ours", "-",
                 f"TV = {tv:.1f} points", "reported, no criterion", "info", must_hold=False)


#: The paper's tables as the figures of each experiment's runs (see :func:`published`).
_PUBLISHED_TABLES = {
    # experiment: (table, {run: column prefix}, baseline column, performance)
    "base": (P.TABLE1, {"base": "tavc", "base-random": "random"}, "T", {}),
    "vacancy": (P.TABLE2, {"vacancy": "tavc", "vacancy-random": "random"}, "C", {}),
    "no-vacancy": (P.TABLE3, {"no-vacancy": "tavc"}, None, {}),
    "heterogeneous": (P.TABLE4, {"heterogeneous": "tavc", "heterogeneous-random": "random"},
                      "T", {"heterogeneous": P.TABLE4["performance_tavc"],
                            "heterogeneous-random": P.TABLE4["performance_random"]}),
}


def published(name: str):
    """The paper's own figures for experiment ``name``, keyed by its runs, or None.

    Table 3's experiment compares with Table 2's learners (``states_not_different``
    against ``vacancy``), so its figures include Table 2's TAVC columns as ``vacancy``.

    Examples
    --------
    >>> sorted(published("base").runs), published("hand-coded") is None
    (['base', 'base-random'], True)
    """
    from tavc_sched.simulation.experiments.published import Published, PublishedRun

    if name not in _PUBLISHED_TABLES:
        return None
    table, columns, baseline, performance = _PUBLISHED_TABLES[name]

    def run(t, prefix):
        sd = t.get(f"{prefix}_sd")
        return PublishedRun(tuple(t["states"]), tuple(t[f"{prefix}_mu"]),
                            None if sd is None else tuple(sd), int(t["trials"]))

    runs = {r: run(table, prefix) for r, prefix in columns.items()}
    if name == "no-vacancy":
        runs["vacancy"] = run(P.TABLE2, "tavc")
    base = None if baseline is None else dict(zip(table["states"], table[baseline], strict=True))
    return Published(runs, base, performance)


def published_verdicts(name: str, spec) -> pd.DataFrame | None:
    """Each claim of experiment ``name`` judged on the paper's own figures (or None)."""
    from tavc_sched.simulation.experiments.published import judge_published

    figures = published(name)
    return None if figures is None else judge_published(spec, figures)


#: How a claim is labelled whose criterion the paper's own figures fail.
STRICTER = ("not required: the paper's own figures fail this criterion (stricter than what "
            "the paper showed)")


def published_claims(source: str, verdicts: pd.DataFrame, checks: pd.DataFrame
                     ) -> tuple[list[Claim], str]:
    """Report rows of the criteria run on the paper's own figures, and the table's line.

    One info row per claim of the experiment file (named as in ``checks``), saying
    whether its criterion passes or fails on the paper's figures, or that the paper
    gives none; the line sums them up ("criterion run on the paper's own numbers: ...").
    """
    from tavc_sched.simulation.experiments.spec import CLAIM_KINDS

    names: dict[int, str] = {}
    for i, c in zip(checks.get("claim_index", []), checks["claim"], strict=True):
        # A claim judged in several rows (one per run) is named by its kind.
        names[int(i)] = str(c) if int(i) not in names else CLAIM_KINDS[
            str(checks.loc[checks["claim_index"] == i, "kind"].iloc[0])][0]
    rows, tally = [], {"passes": [], "fails": [], "not given": []}
    for v in verdicts.itertuples(index=False):
        name = names.get(int(v.claim_index), v.kind)
        word = "not given" if v.holds is None or pd.isna(v.holds) else (
            "passes" if bool(v.holds) else "fails")
        tally[word].append(name)
        rows.append(Claim(f"{source} [paper's own numbers]", name, str(v.criterion),
                          f"{word}: {v.observed}" if word != "not given" else str(v.observed),
                          v.method or "-", "info", must_hold=False))
    line = (f"{source}: criterion run on the paper's own numbers: {len(tally['passes'])} pass"
            f", {len(tally['fails'])} fail" + (f" ({'; '.join(tally['fails'])}: {STRICTER})" if tally["fails"] else "")
            + f", {len(tally['not given'])} not given (the paper prints no figures for them)")
    return rows, line


def experiment_claims(source: str, result, *, skip: Set[str] = frozenset(),
                      must_hold: bool = True, verdicts: pd.DataFrame | None = None
                      ) -> list[Claim]:
    """The experiment's own measured claims (``checks`` frame) as report claims.

    Claims whose text is in ``skip`` are left out (a check reporting two experiments
    drops those the other experiment already makes about the same runs). With
    ``verdicts`` (:func:`published_verdicts`), a claim whose criterion fails on the
    paper's own figures is labelled :data:`STRICTER` and is not required.
    """
    failing = set() if verdicts is None else {
        int(v.claim_index) for v in verdicts.itertuples(index=False)
        if v.holds is not None and not pd.isna(v.holds) and not bool(v.holds)}
    claims = []
    for row in result.checks.itertuples(index=False):
        if str(row.claim) in skip:
            continue
        criterion = "as stated (Student's t at 90 %)" if "p <" in str(row.expected) else "as stated"
        if getattr(row, "learning_effect", None) is not None and not pd.isna(row.learning_effect):
            criterion += " + learning effect"
        stricter = int(getattr(row, "claim_index", -1)) in failing
        if stricter:
            criterion += f"; {STRICTER}"
        claims.append(Claim(source, str(row.claim), str(row.expected), str(row.observed),
                            criterion, "pass" if bool(row.holds) else "fail",
                            must_hold=must_hold and not stricter))
    return claims


def frozen_table(result, run: str) -> pd.DataFrame:
    """Per state: the learning run beside its frozen twin, and the one-sided paired p of
    each direction (``p_learning_greater``: more time in the state with learning)."""
    from tavc_sched.simulation.experiments.running import TWIN_STATE_TESTS, frozen_name

    twin = frozen_name(run)
    learn = result.run_table(run).set_index("state")
    frozen = result.run_table(twin).set_index("state")
    states = list(learn.index) + [s for s in frozen.index if s not in learn.index]
    table = pd.DataFrame({
        "state": states,
        "learning_mean": [float(learn["mean"].get(s, 0.0)) for s in states],
        "learning_sd": [float(learn["sd"].get(s, 0.0)) for s in states],
        "frozen_mean": [float(frozen["mean"].get(s, 0.0)) for s in states],
        "frozen_sd": [float(frozen["sd"].get(s, 0.0)) for s in states],
    })
    for claim, alternative in TWIN_STATE_TESTS.items():
        stat = result.statistics[result.statistics["claim"] == claim].set_index("state")
        table[f"p_learning_{alternative}"] = [float(stat["p"].get(s, np.nan)) if len(stat)
                                              else np.nan for s in states]
    return table


def census_table(result) -> pd.DataFrame:
    """The policy census of every learning run: ``run, time_h, policy, robots``."""
    frames = [c.assign(run=run) for run, c in result.census.items()]
    if not frames:
        return pd.DataFrame(columns=["run", "time_h", "policy", "robots"])
    out = pd.concat(frames, ignore_index=True)
    return out[["run", "time_h", "policy", "robots"]]


def save_figures(ctx: Context, result, name: str, captions: Mapping[str, str],
                 paper: Mapping[str, float] | None = None) -> dict[str, str]:
    """Save the experiment's figures as PNGs; return caption -> path relative to the report."""
    out = {}
    for key, fig in result.figures(paper=paper).items():
        out[captions.get(key, f"{name}: {key}")] = ctx.save_figure(fig, f"{name}_{key}")
    return out


def quick_note(ctx: Context) -> list[str]:
    if not ctx.quick:
        return []
    return [f"--quick: {QUICK_TRIALS} trials per run and shorter trials than the paper's; "
            "significance tests have less power than with the paper's counts."]


def save_curve(ctx: Context, c, name: str, paper: Mapping[str, list]) -> dict[str, str]:
    """The learning curve's figure, with the paper's 10-h figure of the predicted state."""
    share = dict(zip(paper["states"], paper["tavc_mu"], strict=True)).get(c.predicted)
    fig = c.figure(paper=None if share is None else {"predicted_share": share, "horizon_h": 10.0})
    path = ctx.save_figure(fig, f"{name}_curve")
    caption = (f"{name}: learning curve of the predicted state {c.predicted} and performance over "
               "the training horizon, learning against its frozen twin and random, 90 % bands; "
               "red cross: the paper's figure at 10 h")
    return {caption: path}


def table_check(ctx: Context, *, name: str, title: str, experiment_name: str, source: str,
                paper: Mapping[str, list], rows: tuple[tuple[str, str], ...],
                captions: Mapping[str, str], extra_seeds: Sequence[int] = FRESH_SEEDS,
                sets: Sequence[str] = ("paper-horizon", "working")) -> CheckResult:
    """One check of Tables 1-4: paper beside ours, the measured claims, TV distances, the
    learning curve, and the other parameter sets on their seed sets."""
    tables, claims, figures = {}, [], {}
    notes = [learning_note(), *quick_note(ctx), SEED_LABELS]
    c = curve(ctx, experiment_name)
    figures.update(save_curve(ctx, c, name, paper))
    tables["learning_curve"] = c.points
    tables["learning_curve_effects"] = c.effects
    if len(c.modal):
        tables["learning_curve_modal"] = c.modal
    tables["learning_curve_onset"] = c.onset
    if len(c.structure):
        tables["base_end_structure"] = c.structure
    tables["convergence_fixed_vs_measured"] = c.convergence
    claims += curve_claims(source, c)
    from tavc_sched.simulation.experiments.running import EXPERIMENTS, _load

    spec = EXPERIMENTS[experiment_name]
    selection = _load(spec, spec.main, {}).learner.selection
    chosen = parameter_sets(ctx, extra_seeds, sets, calibration=selection == "softmax",
                            selection=selection)
    for skipped in sorted(set(sets) - {p for _, p, _ in chosen}):
        notes.append(f"The {skipped} set defines these learners exactly as an earlier set does "
                     "(the same parameters and horizon), so its runs are those rows'.")
    if ctx.run_seed is None and "paper-horizon" in sets:
        claims += recorded_validation(source, experiment_name)
    verdicts = published_verdicts(experiment_name, spec)
    for label, parameters, seed in chosen:
        result = experiment(ctx, experiment_name, parameters, seed)
        tag = "" if parameters == "paper" else f" [{label}]"
        suffix = "" if parameters == "paper" else label_suffix(label)
        src = source + tag
        if parameters == "paper":
            for run, prefix in rows:
                frame = side_by_side(result, run, paper, prefix)
                tables[f"{run}_vs_paper"] = frame
                claims.append(tv_claim(source, run, frame, prefix))
            tables["statistics"] = result.statistics
            if len(result.traversal_times):
                tables["traversal_times"] = result.traversal_times
            figures.update(save_figures(ctx, result, name, captions,
                                        paper=dict(zip(paper["states"], paper["tavc_mu"],
                                                       strict=True))))
        if parameters == "paper" and spec.predicted is not None:
            notes.insert(0, share_note(source, result))
            eq = equilibria_of(ctx, result)
            if eq is not None:
                rows, line = equilibrium_claims(source, eq, result)
                claims = rows + claims
                notes.insert(0, line)
                tables["equilibria"] = equilibria_table(eq)
        if parameters == "paper" and verdicts is not None:
            rows, line = published_claims(source, verdicts, result.checks)
            claims = rows + claims
            notes.insert(0, line)
            tables["paper_own_numbers"] = verdicts
        claims = experiment_claims(src, result, must_hold=parameters == "paper",
                                   verdicts=verdicts) + claims
        if result.spec.main in result.census:
            tables[f"{result.spec.main}_vs_frozen{suffix}"] = frozen_table(result, result.spec.main)
            tables[f"policy_census{suffix}"] = census_table(result)
        perf = result.performance.groupby("run")["value_per_hour"].agg(["mean", "std"])
        notes.append(f"Performance{tag} (value per hour, stable period): "
                     + "; ".join(f"{r} {m:,.0f} (s.d. {s:,.0f})" for r, (m, s) in perf.iterrows()))
    return CheckResult(name, title, claims, tables=tables, figures=figures, notes=notes)


#: Trials and hours per pinned allocation of the equilibrium computation (§7.2), by run
#: kind: the full run, ``--quick``, and the spatial backend (0.7 s per 10-h trial).
EQUILIBRIA_SIZE = {"full": (8, 20.0), "quick": (3, 5.0), "spatial": (2, 2.0)}


def settled_scenario(scenario):
    """``scenario`` as its stable period finds it: the robots its breakdowns remove are
    gone (the named robot, else the last one: identical robots are interchangeable) and
    no event is left. None when a breakdown by circuit leaves unknown which group lost
    a robot (robots of several groups)."""
    import dataclasses

    robots = list(scenario.robots)
    groups = {r.group for r in robots}
    for e in scenario.events:
        if e.kind != "remove_robot":
            continue
        if e.robot is not None:
            robots = [r for r in robots if r.name != e.robot]
        elif len(groups) > 1:
            return None
        else:
            robots.pop()
    return dataclasses.replace(scenario, robots=tuple(robots), events=())


def equilibria_of(ctx: Context, result):
    """The pinned-allocation equilibria (``tavc equilibria``) of the main run's settled
    scenario, shared through the context, or None (see :func:`settled_scenario`)."""
    from tavc_sched.simulation.analysis.equilibria import scenario_equilibria
    from tavc_sched.simulation.experiments.running import _load

    spec = result.spec
    scenario = settled_scenario(_load(spec, spec.main, {}))
    if scenario is None:
        return None
    size = "spatial" if ctx.backend == "spatial" else ("quick" if ctx.quick else "full")
    trials, hours = EQUILIBRIA_SIZE[size]
    return ctx.shared(f"equilibria:{spec.name}", lambda: scenario_equilibria(
        scenario, backend=ctx.backend, trials=trials, hours=hours))


def equilibrium_claims(source: str, eq, result) -> tuple[list[Claim], str]:
    """§7.2's argument beside the learners: the optimum, the equilibria of the learners'
    reward and whether the predicted state is one (info rows), and the table's sentence
    saying why the predicted state is or is not where learners can settle."""
    labels = eq.labels
    pred = result.spec.predicted
    optimum, equilibria = labels[eq.optimum], [labels[i] for i in eq.equilibria]
    modal = result.run_table(result.spec.main).set_index("state")["mean"].idxmax()
    size = f"{eq.trials} trials x {eq.hours:g} h per allocation, {eq.backend}"
    poa = "-" if eq.price_of_anarchy is None else f"{eq.price_of_anarchy:.4f}"
    rows = [
        Claim(f"{source} [§7.2 equilibria]", "the throughput optimum of the pinned allocations",
              f"{pred} (the TAVC model)", f"{optimum} ({eq.throughput[eq.optimum].mean:,.0f} "
              f"value/h)", f"pinned-allocation simulation ({size})", "info", must_hold=False),
        Claim(f"{source} [§7.2 equilibria]", "allocations where no robot gains by changing "
              "circuit alone (payoff E[w/t], the learners' reward)", "-",
              f"{', '.join(equilibria) or 'none'}; price of anarchy {poa}; learners' largest "
              f"mean state {modal}" + ("" if modal in equilibria else " (not an equilibrium)"),
              f"every unilateral deviation tested ({size})", "info", must_hold=False)]
    if pred in equilibria:
        why = (f"{pred} is an equilibrium of the learners' reward (no robot gains by changing "
               "circuit alone), so §7.2's argument does not explain a failure to reach it")
    else:
        index = labels.index(pred) if pred in labels else None
        moves = sorted((d for d in eq.deviations if d.state == index and d.profitable),
                       key=lambda d: -d.gain.mean)
        why = f"{pred} is not an equilibrium of the learners' reward"
        if moves:
            d = moves[0]
            cls = eq.classes[d.robot_class].name
            ci = ("" if d.gain.low is None else
                  f", 90 % CI {d.gain.low:+.2f}..{d.gain.high:+.2f}")
            why += (f": a {cls} robot on {eq.circuits[d.source]} earns "
                    f"{d.payoff_now.mean:.2f} value/s per traversal, and moving to "
                    f"{eq.circuits[d.target]} ({labels[d.to_state]}) earns "
                    f"{d.payoff_after.mean:.2f} (gain {d.gain.mean:+.2f}{ci})")
        why += (f"; the equilibria are {', '.join(equilibria) or 'none'}, so §7.2's own argument "
                f"predicts that the learners do not settle on {pred}"
                + (" although it is the throughput optimum" if optimum == pred else ""))
    return rows, f"{source}: §7.2's argument, computed ({size}): {why}"


def equilibria_table(eq) -> pd.DataFrame:
    """One row per allocation: its throughput, whether it is an equilibrium, and its most
    profitable unilateral move (the gain and its interval; negative: none pays)."""
    rows = []
    for d in eq.to_dict()["states"]:
        move = d.get("best_deviation") or {}
        gain = move.get("gain") or {}
        ci = gain.get("ci") or [None, None]
        rows.append({"state": d["state"], "value_per_hour": d["throughput"]["mean"],
                     "equilibrium": d["equilibrium"],
                     "best_move": (f"{move['class']} {move['from']} -> {move['to']} "
                                   f"({move['to_state']})") if move else None,
                     "gain": gain.get("mean"), "gain_ci_low": ci[0], "gain_ci_high": ci[1]})
    return pd.DataFrame(rows)


def share_note(source: str, result) -> str:
    """The predicted state's share in the learning run, its frozen twin and the random
    control, each as mean, median and the trials in which it is modal or holds over half
    the window: a mean over a few lock-in trials says little on its own."""
    from tavc_sched.simulation.analysis.metrics import share_text
    from tavc_sched.simulation.experiments.running import frozen_name

    state = result.spec.predicted
    parts = []
    for role, run in (("learning", result.spec.main), ("frozen", frozen_name(result.spec.main)),
                      ("random", result.spec.control)):
        if run not in result.logs:
            continue
        table = result.run_table(run).set_index("state")
        if state in table.index:
            row = {"state": state, **table.loc[state].to_dict()}
            parts.append(f"{role} {share_text(row).removeprefix(f'{state}: ')}")
        else:
            parts.append(f"{role} never in {state}")
    return f"{source}: the predicted state {state}: " + "; ".join(parts)


def mean_share(result, run: str, state: str) -> float:
    table = result.run_table(run).set_index("state")
    return float(table["mean"].get(state, np.nan))
