"""Experiments as data: the runs, controls and claims of an experiment, read from TOML.

An experiment file (``models/experiments/*.toml`` holds the paper's five) names

- its *runs*: a scenario file each, a role (``tavc`` learns; ``random`` and
  ``hand-coded`` are controls) and the run whose end states it continues
  (``depends_on``: base -> vacancy). Every learning run gets its frozen twin
  (:func:`frozen_name`) without being listed;
- the *main* run, its *control*, the predicted state, the trial count, the policy-census
  hours and the lines of the performance figure;
- its *claims*, each one of a closed vocabulary (:data:`CLAIM_KINDS`), so that a new
  breakdown study needs a file, not Python.

:func:`load_experiment` reads a file and checks it strictly: an unknown key, a run that
is not defined, a cycle of ``depends_on``, a claim kind outside the vocabulary or a
missing claim parameter is a :class:`~tavc_sched._errors.ModelError` naming the file and
the key. ``tavc validate FILE`` and ``tavc experiment FILE`` read it so.

Example file (scenario paths are relative to the file)::

    [experiment]
    name = "base"
    title = "Base distribution: six robots"
    trials = 20
    main = "base"
    control = "base-random"
    predicted = "3:3"

    [[runs]]
    name = "base"
    scenario = "../scenarios/base.toml"
    role = "tavc"

    [[runs]]
    name = "base-random"
    scenario = "../scenarios/base_random.toml"
    role = "random"

    [[lines]]
    label = "TAVC"
    runs = ["base"]

    [[claims]]
    kind = "modal"
"""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tavc_sched._errors import ModelError
from tavc_sched.model.kinds import read_toml
from tavc_sched.simulation._validate import (
    _check_keys,
    _integer,
    _number,
    _string,
    _table,
)

__all__ = [
    "ROLES",
    "CLAIM_KINDS",
    "RunSpec",
    "ClaimSpec",
    "ExperimentSpec",
    "EXPERIMENTS_DIR",
    "frozen_name",
    "load_experiment",
    "check_meaning",
    "experiment_from_mapping",
    "shipped_experiments",
    "shipped_runs",
    "experiment_spec",
]

#: Run roles: learning runs, their frozen twins, and the paper's two controls.
ROLES = ("tavc", "frozen", "random", "hand-coded")

#: Where the shipped experiment files live (``models/experiments`` of the repository).
EXPERIMENTS_DIR = Path(__file__).resolve().parents[2] / "models" / "experiments"

#: The claim vocabulary: kind -> (what it checks, its parameters). Every test is at
#: :data:`tavc_sched.simulation.analysis.stats.ALPHA` (the paper's 90 %); a claim about the
#: learners also needs its paired learning effect (``experiments.LEARNING_CRITERION``).
CLAIM_KINDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "modal": ("the predicted state beats the runner-up within trials (paired)", ()),
    "share_above_control": ("the predicted state's share is above the control's", ()),
    "modal_above_all": ("the predicted state is above every other state (paired)", ()),
    "largest_relative_increase": ("the predicted state has the largest relative increase "
                                  "of its share over the control's (Fig. 9 b)", ()),
    "performance_above_control": ("performance is above the control's", ()),
    "control_matches_baseline": ("the control's distribution is within tv_below points "
                                 "(total variation) of the binomial baseline", ("tv_below",)),
    "breakdown_removed": ("every continuation run removed a robot in every trial", ()),
    "performance_above": ("performance is above run `against`", ("against",)),
    "performance_drop": ("performance in the main run's convergence period is below the "
                         "stable performance of run `reference`", ("reference",)),
    "states_not_different": ("no state's share differs from run `against`", ("against",)),
    "performance_not_different": ("performance does not differ from run `against`",
                                  ("against",)),
    "performance_stable": ("performance is the same in the convergence and stable periods",
                           ()),
    "group_gap": ("robots of the first group value the high-value circuit more than those "
                  "of the second (Q(high) - Q(low), paired over trials)", ("groups",)),
}

#: Optional keys of every claim: its wording and the label of its statistics row.
_CLAIM_OPTIONAL = ("claim", "statistic")


def frozen_name(run: str) -> str:
    """The name of the frozen twin of learning run ``run``.

    Examples
    --------
    >>> frozen_name("vacancy")
    'vacancy-frozen'
    """
    return f"{run}-frozen"


@dataclass(frozen=True)
class RunSpec:
    """One run: a scenario file, its role, and the run whose end states it continues.

    ``scenario`` is a path, relative to the experiment file's folder.

    Examples
    --------
    >>> RunSpec("vacancy", "vacancy.toml", "tavc", depends_on="base").depends_on
    'base'
    """

    name: str
    scenario: str
    role: str
    depends_on: str | None = None
    twin_of: str | None = None

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ModelError(f"unknown run role {self.role!r}; expected one of "
                             f"{', '.join(r for r in ROLES if r != 'frozen')}",
                             key=f"runs.{self.name}.role")
        if (self.role == "frozen") != (self.twin_of is not None):
            raise ModelError("a frozen run names the learning run it mirrors (twin_of), "
                             "and only a frozen run does", key=f"runs.{self.name}.twin_of")

    @property
    def learns(self) -> bool:
        """Whether this run's robots learn (TAVC runs; not their frozen twins or controls)."""
        return self.role == "tavc"


def _with_twins(runs: Sequence[RunSpec]) -> dict[str, RunSpec]:
    """``runs`` plus the frozen twin of every learning run (DESIGN.md, "Controls").

    A twin runs the same scenario with the same seeds and learning rate 0; the twin of a
    continuation continues from the twin of its dependency, so a frozen chain never
    learns anywhere.
    """
    out = {r.name: r for r in runs}
    for r in runs:
        if r.learns:
            dep = None if r.depends_on is None else frozen_name(r.depends_on)
            out[frozen_name(r.name)] = RunSpec(frozen_name(r.name), r.scenario, "frozen", dep,
                                               twin_of=r.name)
    return out


@dataclass(frozen=True)
class ClaimSpec:
    """One claim of an experiment: a kind of :data:`CLAIM_KINDS` and its parameters.

    ``claim`` is the claim's wording in the result's ``checks`` (default: the kind's);
    ``statistic`` the label of the statistics row it adds, where it adds one.

    Examples
    --------
    >>> ClaimSpec("performance_above", against="hand-coded").against
    'hand-coded'
    """

    kind: str
    claim: str | None = None
    statistic: str | None = None
    against: str | None = None
    reference: str | None = None
    tv_below: float | None = None
    groups: tuple[str, str] | None = None

    def __post_init__(self) -> None:
        if self.kind not in CLAIM_KINDS:
            raise ModelError(f"unknown claim kind {self.kind!r}; expected one of "
                             f"{', '.join(CLAIM_KINDS)}", key="claims.kind")
        for name in CLAIM_KINDS[self.kind][1]:
            if getattr(self, name) is None:
                raise ModelError(f"a {self.kind} claim needs {name}", key=f"claims.{name}")

    @property
    def run(self) -> str | None:
        """The other run this claim compares with, if any."""
        return self.against if self.against is not None else self.reference


@dataclass(frozen=True)
class ExperimentSpec:
    """An experiment: its runs, the main run and its control, figure lines and claims.

    ``lines`` maps a legend label to a chain of runs drawn one after the other in the
    performance figure (``("base", "vacancy")``: the base trial, then its continuation).
    ``run_specs`` holds every run of the experiment, frozen twins included; ``folder``
    is where the runs' scenario paths start.
    """

    name: str
    title: str
    trials: int
    main: str
    control: str
    lines: tuple[tuple[str, tuple[str, ...]], ...]
    extra: tuple[str, ...] = ()
    paper: str = ""
    predicted: str | None = None
    #: Whether the stable period starts where the paper's stability rule puts it
    #: (:func:`convergence.measured_convergence` on the main run) instead of at the
    #: scenario's fixed convergence period: where the paper says it measured it (Table 4).
    measured_convergence: bool = False
    run_specs: Mapping[str, RunSpec] = field(default_factory=dict)
    claims: tuple[ClaimSpec, ...] = ()
    #: When the policy census of a learning run is taken (hours), besides the run's end.
    census_hours: tuple[float, ...] = ()
    folder: Path = EXPERIMENTS_DIR
    file: str | None = None
    #: Where ``tavc experiment list`` names it among the shipped experiments.
    order: int | None = None

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise ModelError(f"an experiment needs at least one trial, got {self.trials}",
                             file=self.file, key="experiment.trials")
        named = [("experiment.main", self.main), ("experiment.control", self.control),
                 *[("experiment.extra", r) for r in self.extra],
                 *[(f"lines.{label}", r) for label, chain in self.lines for r in chain],
                 *[(f"claims[{i}].{c.kind}", c.run) for i, c in enumerate(self.claims)
                   if c.run is not None]]
        for key, run in named:
            if run not in self.run_specs:
                raise ModelError(f"experiment {self.name!r} names an unknown run {run!r}; "
                                 f"its runs are {', '.join(self.own_runs)}",
                                 file=self.file, key=key)
        for run in self.run_specs.values():
            if run.depends_on is not None and run.depends_on not in self.run_specs:
                raise ModelError(f"run {run.name!r} continues an unknown run "
                                 f"{run.depends_on!r}", file=self.file,
                                 key=f"runs.{run.name}.depends_on")
        self._check_chains()
        needs_predicted = [c.kind for c in self.claims
                           if c.kind in ("modal", "share_above_control")]
        if needs_predicted and self.predicted is None:
            raise ModelError(f"a {needs_predicted[0]} claim needs the experiment's "
                             "predicted state", file=self.file, key="experiment.predicted")

    def _check_chains(self) -> None:
        for start in self.run_specs:
            seen = [start]
            dep = self.run_specs[start].depends_on
            while dep is not None:
                if dep in seen:
                    raise ModelError("depends_on makes a cycle: " + " -> ".join([*seen, dep]),
                                     file=self.file, key=f"runs.{start}.depends_on")
                seen.append(dep)
                dep = self.run_specs[dep].depends_on if dep in self.run_specs else None

    @property
    def own_runs(self) -> tuple[str, ...]:
        """The runs the file defines (no frozen twins)."""
        return tuple(r for r, s in self.run_specs.items() if s.role != "frozen")

    def run(self, name: str) -> RunSpec:
        """The :class:`RunSpec` of run ``name``."""
        try:
            return self.run_specs[name]
        except KeyError:
            raise ModelError(f"experiment {self.name!r} has no run {name!r}",
                             file=self.file) from None

    @property
    def runs(self) -> tuple[str, ...]:
        """Every run needed, dependencies first."""
        wanted = [self.main, self.control, *self.extra]
        for _, chain in self.lines:
            wanted.extend(chain)
        wanted.extend(c.run for c in self.claims if c.run is not None)
        order: list[str] = []

        def visit(name: str) -> None:
            dep = self.run_specs[name].depends_on if name in self.run_specs else None
            if dep is not None:
                visit(dep)
            if name not in order:
                order.append(name)

        for name in list(wanted):
            if name in self.run_specs and self.run_specs[name].learns:
                wanted.append(frozen_name(name))
        for name in wanted:
            visit(name)
        return tuple(order)

    @property
    def learning_chain(self) -> tuple[str, ...]:
        """The learning runs, in the order the file defines them (dependencies first in
        the shipped files): what an experiment sweep records (:mod:`tavc_sched.sweeps`).

        Examples
        --------
        >>> experiment_spec("no-vacancy").learning_chain
        ('base', 'vacancy', 'no-vacancy')
        """
        return tuple(r for r in self.own_runs if self.run_specs[r].learns)

    def scenario_path(self, run: str, scenario_dir: Path | None = None) -> Path:
        """The scenario file of ``run``: relative to the experiment's folder, or, with
        ``scenario_dir``, the file of that name in ``scenario_dir``."""
        path = Path(self.run(run).scenario)
        if scenario_dir is not None:
            return Path(scenario_dir) / path.name
        # normpath, not resolve: "../scenarios/x.toml" names the file as the scenario
        # folder does, symbolic links kept (a trial store records the scenario, not this).
        return path if path.is_absolute() else Path(os.path.normpath(self.folder / path))


# --------------------------------------------------------------------------------------
# Reading files

_EXPERIMENT_KEYS = ("name", "title", "paper", "trials", "main", "control", "predicted",
                    "extra", "measured_convergence", "census_hours", "order")
_RUN_KEYS = ("name", "scenario", "role", "depends_on")
_TOP_KEYS = ("experiment", "runs", "lines", "claims")


def _strings(value: Any, *, file: str | None, key: str) -> tuple[str, ...]:
    if not isinstance(value, list):
        raise ModelError(f"expected a list of names, got {value!r}", file=file, key=key)
    return tuple(_string(v, file=file, key=f"{key}[{i}]") for i, v in enumerate(value))


def _entries(data: Mapping[str, Any], name: str, *, file: str | None,
             required: bool = True) -> list[Mapping[str, Any]]:
    raw = data.get(name, [])
    if not isinstance(raw, list) or (required and not raw):
        raise ModelError(f"expected one or more [[{name}]] tables", file=file, key=name)
    return [_table(t, file=file, key=f"{name}[{i}]") for i, t in enumerate(raw)]


def _runs(data: Mapping[str, Any], *, file: str | None) -> dict[str, RunSpec]:
    runs: list[RunSpec] = []
    for i, raw in enumerate(_entries(data, "runs", file=file)):
        _check_keys(raw, _RUN_KEYS, file=file, key=f"runs[{i}]")
        for k in ("name", "scenario", "role"):
            if k not in raw:
                raise ModelError(f"missing key {k!r}", file=file, key=f"runs[{i}]")
        name = _string(raw["name"], file=file, key=f"runs[{i}].name")
        if name in {r.name for r in runs} or name.endswith("-frozen"):
            raise ModelError(f"run {name!r} is defined twice (a learning run's frozen twin "
                             "is added without being listed)", file=file, key=f"runs[{i}].name")
        role = _string(raw["role"], file=file, key=f"runs[{i}].role")
        if role not in ROLES or role == "frozen":
            raise ModelError(f"unknown run role {role!r}; expected one of tavc, random, "
                             "hand-coded", file=file, key=f"runs[{i}].role")
        dep = raw.get("depends_on")
        runs.append(RunSpec(
            name, _string(raw["scenario"], file=file, key=f"runs[{i}].scenario"), role,
            None if dep is None else _string(dep, file=file, key=f"runs[{i}].depends_on")))
    return _with_twins(runs)


def _lines(data: Mapping[str, Any], *, file: str | None) -> tuple[tuple[str, tuple[str, ...]], ...]:
    out = []
    for i, raw in enumerate(_entries(data, "lines", file=file, required=False)):
        _check_keys(raw, ("label", "runs"), file=file, key=f"lines[{i}]")
        out.append((_string(raw.get("label"), file=file, key=f"lines[{i}].label"),
                    _strings(raw.get("runs"), file=file, key=f"lines[{i}].runs")))
    return tuple(out)


def _claim(raw: Mapping[str, Any], *, file: str | None, key: str) -> ClaimSpec:
    kind = _string(raw.get("kind"), file=file, key=f"{key}.kind")
    if kind not in CLAIM_KINDS:
        raise ModelError(f"unknown claim kind {kind!r}; expected one of "
                         f"{', '.join(CLAIM_KINDS)}", file=file, key=f"{key}.kind")
    params = CLAIM_KINDS[kind][1]
    _check_keys(raw, ("kind", *_CLAIM_OPTIONAL, *params), file=file, key=key)
    for name in params:
        if name not in raw:
            raise ModelError(f"a {kind} claim needs {name}", file=file, key=f"{key}.{name}")
    values: dict[str, Any] = {k: _string(raw[k], file=file, key=f"{key}.{k}")
                              for k in ("claim", "statistic", "against", "reference") if k in raw}
    if "tv_below" in raw:
        values["tv_below"] = _number(raw["tv_below"], file=file, key=f"{key}.tv_below",
                                     minimum=0.0, strict=True)
    if "groups" in raw:
        groups = _strings(raw["groups"], file=file, key=f"{key}.groups")
        if len(groups) != 2 or groups[0] == groups[1]:
            raise ModelError(f"expected two different group names, got {list(groups)}",
                             file=file, key=f"{key}.groups")
        values["groups"] = groups
    return ClaimSpec(kind, **values)


def experiment_from_mapping(data: Mapping[str, Any], *, file: str | None = None,
                            folder: str | Path | None = None) -> ExperimentSpec:
    """An :class:`ExperimentSpec` from the tables of an experiment file.

    ``folder`` is where the runs' scenario paths start (default: the shipped
    ``models/experiments``).

    Examples
    --------
    >>> spec = experiment_from_mapping({
    ...     "experiment": {"name": "mine", "title": "Mine", "trials": 4, "main": "base",
    ...                    "control": "base-random", "predicted": "3:3"},
    ...     "runs": [{"name": "base", "scenario": "../scenarios/base.toml", "role": "tavc"},
    ...              {"name": "base-random", "scenario": "../scenarios/base_random.toml",
    ...               "role": "random"}],
    ...     "claims": [{"kind": "modal"}, {"kind": "control_matches_baseline", "tv_below": 5}]})
    >>> spec.runs
    ('base', 'base-random', 'base-frozen')
    >>> experiment_from_mapping({"experiment": {}, "runs": [], "claim": []})
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: claim: unknown key; expected one of claims, experiment, lines, runs
    """
    _check_keys(data, _TOP_KEYS, file=file, key="")
    head = _table(data.get("experiment"), file=file, key="experiment")
    _check_keys(head, _EXPERIMENT_KEYS, file=file, key="experiment")
    for k in ("name", "title", "trials", "main", "control"):
        if k not in head:
            raise ModelError(f"missing key {k!r}", file=file, key="experiment")

    def text(k: str) -> str:
        return _string(head[k], file=file, key=f"experiment.{k}")

    measured = head.get("measured_convergence", False)
    if not isinstance(measured, bool):
        raise ModelError(f"expected true or false, got {measured!r}", file=file,
                         key="experiment.measured_convergence")
    census = head.get("census_hours", [])
    if not isinstance(census, list):
        raise ModelError(f"expected a list of hours, got {census!r}", file=file,
                         key="experiment.census_hours")
    return ExperimentSpec(
        name=text("name"), title=text("title"),
        trials=_integer(head["trials"], file=file, key="experiment.trials", minimum=2),
        main=text("main"), control=text("control"), lines=_lines(data, file=file),
        extra=_strings(head.get("extra", []), file=file, key="experiment.extra"),
        paper=text("paper") if "paper" in head else "",
        predicted=text("predicted") if "predicted" in head else None,
        measured_convergence=measured, run_specs=_runs(data, file=file),
        claims=tuple(_claim(c, file=file, key=f"claims[{i}]")
                     for i, c in enumerate(_entries(data, "claims", file=file))),
        census_hours=tuple(_number(h, file=file, key=f"experiment.census_hours[{i}]",
                                   minimum=0.0, strict=True) for i, h in enumerate(census)),
        folder=EXPERIMENTS_DIR if folder is None else Path(folder), file=file,
        order=None if "order" not in head else _integer(head["order"], file=file,
                                                        key="experiment.order", minimum=0))


def load_experiment(path: str | Path) -> ExperimentSpec:
    """Read and check an experiment file (see the module docstring for the format).

    Examples
    --------
    >>> load_experiment(EXPERIMENTS_DIR / "vacancy.toml").runs[:2]
    ('base', 'vacancy')
    """
    path = Path(path)
    spec = experiment_from_mapping(read_toml(path), file=str(path), folder=path.parent)
    for run in spec.own_runs:
        scenario = spec.scenario_path(run)
        if not scenario.is_file():
            raise ModelError(f"no scenario file {scenario}", file=str(path),
                             key=f"runs.{run}.scenario")
    check_meaning(spec)
    return spec


# --------------------------------------------------------------------------------------
# Meaning: what a file names must exist in the scenarios it runs


@dataclass(frozen=True)
class _States:
    """The states a run's stable period can be in: by circuit (``h:l``, robots per
    circuit) or, when its robots form groups, by group (robots of each group on the
    highest-value circuit). ``sizes`` is the most robots of each group (or in all) that
    can be present at the end of a trial."""

    by: str
    n_circuits: int
    groups: tuple[str, ...]
    sizes: tuple[int, ...]
    total: int

    def describe(self) -> str:
        if self.by == "circuit":
            example = ":".join(str(self.total // self.n_circuits + (i < self.total % self.n_circuits))
                               for i in range(self.n_circuits))
            return (f"{self.total} robots on {self.n_circuits} circuits: states are counts per "
                    f"circuit summing to {self.total}, e.g. {example}")
        return (f"groups {', '.join(self.groups)} of at most {', '.join(map(str, self.sizes))} "
                "robots: states count each group's robots on the high-value circuit, e.g. "
                + ":".join(str(n) for n in self.sizes))

    def contains(self, label: str) -> bool:
        parts = label.split(":")
        if not all(p.isdigit() for p in parts):
            return False
        counts = [int(p) for p in parts]
        if self.by == "circuit":
            return len(counts) == self.n_circuits and sum(counts) == self.total
        return (len(counts) == len(self.groups) and sum(counts) <= self.total
                and all(c <= n for c, n in zip(counts, self.sizes, strict=True)))


def _run_states(scenario: Any) -> _States:
    """The state space at the end of a trial of ``scenario`` (its events applied)."""
    groups: dict[str, int] = {}
    for robot in scenario.robots:
        if robot.group:
            groups[robot.group] = groups.get(robot.group, 0) + 1
    total = len(scenario.robots)
    for e in scenario.events:
        if e.kind == "add_robot":
            total += 1
            if e.group:
                groups[e.group] = groups.get(e.group, 0) + 1
        elif e.kind == "remove_robot":
            total -= 1
    k = len(scenario.circuits)
    if len(groups) > 1:
        return _States("group", k, tuple(groups), tuple(groups.values()), total)
    return _States("circuit", k, (), (total,), total)


#: Which learner kinds a run role needs (a role not listed takes any learner).
_ROLE_LEARNERS = {"random": ("random",), "hand-coded": ("fixed",)}


def check_meaning(spec: ExperimentSpec) -> None:
    """Check that what ``spec`` names exists in the scenarios it runs.

    Every state (``predicted``), group (a ``group_gap`` claim's ``groups``), compared
    run (the control, the runs a claim compares with, which must have the main run's
    state space) and role (a ``random`` run needs a random learner, a ``hand-coded`` one a
    fixed allocation, a ``tavc`` run a learner) must fit the scenarios; otherwise a
    :class:`~tavc_sched._errors.ModelError` naming the file and key. :func:`load_experiment`
    calls it; a file that is valid in form but wrong in meaning never starts a run.

    Examples
    --------
    >>> spec = experiment_spec("base")
    >>> check_meaning(spec)
    >>> import dataclasses
    >>> try:
    ...     check_meaning(dataclasses.replace(spec, predicted="7:0", file=None))
    ... except Exception as e:
    ...     print(e)
    experiment.predicted: state '7:0' does not exist in run 'base' (6 robots on 2 circuits: states are counts per circuit summing to 6, e.g. 3:3)
    """
    from tavc_sched.simulation.scenario import load_scenario

    scenarios = {run: load_scenario(spec.scenario_path(run)) for run in spec.own_runs}
    for run, scenario in scenarios.items():
        role = spec.run(run).role
        kind = scenario.learner.kind
        needed = _ROLE_LEARNERS.get(role)
        wrong = (kind not in needed) if needed else (
            role == "tavc" and kind in ("random", "fixed"))
        if wrong:
            want = " or ".join(needed) if needed else "a learning kind (not random or fixed)"
            raise ModelError(f"run {run!r} has role {role!r} but its scenario's learner is "
                             f"kind {kind!r}; expected {want}", file=spec.file,
                             key=f"runs.{run}.role")
    main = _run_states(scenarios[spec.main])
    if spec.predicted is not None and not main.contains(spec.predicted):
        raise ModelError(f"state {spec.predicted!r} does not exist in run {spec.main!r} "
                         f"({main.describe()})", file=spec.file, key="experiment.predicted")
    compared = [("experiment.control", spec.control)] + [
        (f"claims[{i}].against", c.against) for i, c in enumerate(spec.claims)
        if c.kind in ("states_not_different",) and c.against is not None]
    for key, run in compared:
        if run in scenarios and _run_states(scenarios[run]) != main:
            raise ModelError(f"run {run!r} is compared state by state with {spec.main!r} but "
                             f"its states differ ({_run_states(scenarios[run]).describe()}; "
                             f"{spec.main}: {main.describe()})", file=spec.file, key=key)
    for i, c in enumerate(spec.claims):
        if c.groups is None:
            continue
        missing = [g for g in c.groups if g not in main.groups]
        if missing:
            have = ", ".join(main.groups) if main.groups else "none (its robots form no groups)"
            raise ModelError(f"run {spec.main!r} has no robots of group {missing[0]!r}; its "
                             f"groups: {have}", file=spec.file, key=f"claims[{i}].groups")


@functools.cache
def shipped_experiments() -> dict[str, ExperimentSpec]:
    """The paper's experiments, read once from ``models/experiments/``, in the order
    their files give (``[experiment] order``; files without one follow, by name)."""
    specs = [load_experiment(p) for p in sorted(EXPERIMENTS_DIR.glob("*.toml"))]
    last = max((s.order for s in specs if s.order is not None), default=0) + 1
    specs.sort(key=lambda s: last if s.order is None else s.order)
    return {s.name: s for s in specs}


@functools.cache
def shipped_runs() -> dict[str, RunSpec]:
    """Every run of the shipped experiments (a run of one name is the same run in every
    file that names it: checked here)."""
    out: dict[str, RunSpec] = {}
    for spec in shipped_experiments().values():
        for name, run in spec.run_specs.items():
            if name in out and out[name] != run:
                raise ModelError(f"run {name!r} is defined differently in two experiments",
                                 file=spec.file, key=f"runs.{name}")
            out.setdefault(name, run)
    return out


def experiment_spec(experiment: str | Path | ExperimentSpec) -> ExperimentSpec:
    """An experiment given by shipped name, by file path, or as a spec.

    Examples
    --------
    >>> experiment_spec("base").predicted
    '3:3'
    >>> experiment_spec("nonesuch")
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: experiment: unknown experiment 'nonesuch'; expected one of base, vacancy, no-vacancy, hand-coded, heterogeneous, or an experiment file (.toml)
    """
    if isinstance(experiment, ExperimentSpec):
        return experiment
    shipped = shipped_experiments()
    if isinstance(experiment, str) and experiment in shipped:
        return shipped[experiment]
    if str(experiment).endswith(".toml") or Path(experiment).exists():
        return load_experiment(experiment)
    raise ModelError(f"unknown experiment {str(experiment)!r}; expected one of "
                     f"{', '.join(shipped)}, or an experiment file (.toml)", key="experiment")
