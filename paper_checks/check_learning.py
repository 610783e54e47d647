"""What the learners learn (§4.4-4.5): policies, update counts and the lock-in mechanism.

With the paper's γ = 0.95, α = 0.1, ε = 0.1 and Q-tables initialised in ±0.1, the
learners' allocations cannot be told from those of robots that never learn. This check
measures why, on the base experiment (and its vacancy continuation):

* the **policy census**: greedy policies at 2.5 h, 10 h and the end, and how many still
  equal the argmax of the robot's initial (random) table;
* the **update counts**: how many TD updates each (state, action) pair got; the
  explored action of a state gets ``ε/|A|`` of that state's decisions;
* the **time constant** ``1 / (α (1 − γ))`` of a Q-value that bootstraps on itself,
  beside the number of updates an explored action gets in 10 h;
* the **Q trajectories** of typical robots (a figure);
* **the vacancy**: whether robots dedicated to the low-value circuit at the breakdown
  come to choose the high-value one.

Everything claimed is measured here or derived in ``docs/learning.md``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from paper_checks._experiments import (
    experiment,
    label_suffix,
    learning_note,
    parameter_sets,
    quick_note,
    trials_dir,
)
from paper_checks._framework import CheckResult, Claim, Context, timed
from tavc_sched.simulation.analysis import policies

NAME = "learning"
TITLE = "§4.4-4.5: what the learners learn -- policies, update counts, the lock-in mechanism"


def _time_constant(spec) -> float:
    return float("inf") if spec.alpha == 0 or spec.gamma == 1 else 1.0 / (spec.alpha * (1 - spec.gamma))


#: The rewards behind the true gap (docs/learning.md, "The mechanism"), in the learner's
#: unit (10^-3 value per second): staying as the 3rd robot on the high circuit,
#: 2200 / 72.4 s; one traversal as the 4th robot on the low circuit, 2000 / 82.0 s.
REWARD_STAY = 1e-3 * 2200.0 / 72.4
REWARD_SWITCH = 1e-3 * 2000.0 / 82.0


def relative_gap(gamma: float = 0.95) -> float:
    """The true gap between staying and switching, relative to the value of staying.

    Staying is worth ``r / (1 - γ)`` = 0.6077; switching for one traversal and coming
    back is worth 0.02439 + 0.95 · 0.6077 = 0.6017: a gap of 0.0060, 0.99 % of the value.

    Examples
    --------
    >>> round(relative_gap(), 4)
    0.0099
    """
    stay = REWARD_STAY / (1.0 - gamma)
    switch = REWARD_SWITCH + gamma * stay
    return (stay - switch) / stay


def updates_needed(spec) -> float:
    """Updates before an action's estimate is within the true gap: ln(gap) / ln(1 - α).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> round(updates_needed(SimpleNamespace(alpha=0.1, gamma=0.95)))
    44
    """
    import math

    if not 0 < spec.alpha < 1:
        return math.inf
    return math.log(relative_gap(spec.gamma)) / math.log(1.0 - spec.alpha)


def explored_rate(logs) -> float:
    """Median over robots of the explored action's updates per hour in the robot's main
    state (the circuit state it decides in most)."""
    counts = policies.explored_updates(policies.update_counts(logs))
    if counts.empty:
        return 0.0
    counts = counts.assign(visits=counts["most"] + counts["least"])
    main = counts.loc[counts.groupby(["trial", "robot"])["visits"].idxmax()]
    hours = np.array([float(log.meta.get("hours", 0.0)) for log in logs])
    per_hour = main["least"].to_numpy(float) / hours[main["trial"].to_numpy(int)]
    return float(np.median(per_hour))


def update_table(logs, spec) -> pd.DataFrame:
    """Per circuit state: updates of the greedy (most-updated) and explored action."""
    counts = policies.explored_updates(policies.update_counts(logs))
    rows = []
    for state, sub in counts.groupby("state"):
        rows.append({"state": int(state), "robots": len(sub),
                     "greedy_updates_median": float(sub["most"].median()),
                     "explored_updates_median": float(sub["least"].median()),
                     "explored_updates_p90": float(sub["least"].quantile(0.9)),
                     "time_constant_updates": _time_constant(spec)})
    return pd.DataFrame(rows)


def vacancy_response(base_logs, vacancy_logs) -> pd.DataFrame:
    """Robots dedicated to the low circuit at the breakdown: did they turn to the high one?

    Per trial and robot still present: its policy at the breakdown (the base trial's end)
    and at the vacancy run's end, Q(low, high) - Q(low, low) at both, and how many
    updates Q(low, high) got during the vacancy run.
    """
    start = policies.greedy_policies(base_logs, float("inf"))
    end = policies.greedy_policies(vacancy_logs, float("inf"))
    upd = policies.update_counts(vacancy_logs)
    rows = []
    for log_b, log_v, trial in zip(base_logs, vacancy_logs, range(len(base_logs)), strict=True):
        present = set(log_v.robots.loc[log_v.robots["removed_s"].isna(), "robot"])
        qb = _final_q(log_b)
        qv = _final_q(log_v)
        for robot in sorted(present):
            s0 = start[(start.trial == trial) & (start.robot == robot)]
            s1 = end[(end.trial == trial) & (end.robot == robot)]
            if s0.empty or s1.empty or s0["policy"].iloc[0] != "dedicated-low":
                continue
            u = upd[(upd.trial == trial) & (upd.robot == robot) & (upd.state == 1) & (upd.action == 0)]
            rows.append({"trial": trial, "robot": int(robot),
                         "policy_at_end": s1["policy"].iloc[0],
                         "gap_at_breakdown": qb[robot][1, 0] - qb[robot][1, 1],
                         "gap_at_end": qv[robot][1, 0] - qv[robot][1, 1],
                         "updates_low_to_high": int(u["updates"].sum())})
    return pd.DataFrame(rows, columns=["trial", "robot", "policy_at_end", "gap_at_breakdown",
                                       "gap_at_end", "updates_low_to_high"])


def utility_gaps(logs, stable_from_h: float) -> pd.DataFrame:
    """Per robot: its estimated utility gap and ``(w_h - w_l) / p̄`` (§4.5).

    The gap is the mean over the circuit states of ``Q(s, high) - Q(s, low)`` at the end
    of the trial, in reward units; ``p̄`` is the robot's mean traversal time over the
    stable period; ``x = reward_scale (w_h - w_l) / p̄`` is in the same units.
    """
    rows = []
    for trial, log in enumerate(logs):
        scale = float(log.meta["learner"]["reward_scale"])
        w_h, w_l = (float(v) for v in log.meta["values"][:2])
        t = log.traversals[log.traversals["end_s"] >= stable_from_h * 3600.0]
        q = _final_q(log)
        groups = log.robots.set_index("robot")["group"]
        for robot, table in q.items():
            times = t.loc[t["robot"] == robot, "duration_s"]
            if times.empty:
                continue
            rows.append({"trial": trial, "robot": robot, "group": groups.get(robot),
                         "gap": float(np.mean(table[:, 0] - table[:, 1])),
                         "x": scale * (w_h - w_l) / float(times.mean())})
    return pd.DataFrame(rows, columns=["trial", "robot", "group", "gap", "x"])


def utility_correlation(ctx: Context, gamma: float) -> dict[str, float]:
    """§4.5's correlation on the heterogeneous robots, ε-greedy so both actions are learned.

    Runs ``heterogeneous.toml`` with ε-greedy 0.1 and discount ``gamma`` (15 trials of
    25 h; ``--quick``: 5 of 8 h) and correlates, over robots, the utility gap with
    ``(w_h - w_l) / p̄`` (Pearson r and its one-sided p).
    """
    from scipy import stats as sps

    from tavc_sched.simulation.batch.runner import run_trials
    from tavc_sched.simulation.experiments.running import SCENARIO_DIR, run_seed
    from tavc_sched.simulation.scenario import load_scenario

    sc = load_scenario(SCENARIO_DIR / "heterogeneous.toml").with_overrides(
        {"learner.selection": "epsilon", "learner.epsilon": 0.1, "learner.gamma": gamma})
    trials, hours = (5, 8.0) if ctx.quick else (15, None)
    out = trials_dir(ctx, ctx.backend) / "runs" / f"utility-gamma-{gamma:g}"
    logs = ctx.shared(f"utility:{gamma}", lambda: run_trials(
        sc, trials=trials, seed=run_seed(sc, ctx.run_seed), backend=ctx.backend, hours=hours,
        jobs=ctx.jobs, out=out, progress=not ctx.quiet, label=f"utility γ={gamma:g}"))
    stable = sc.convergence_hours * (1.0 if hours is None else hours / sc.hours)
    gaps = utility_gaps(logs, stable)
    r = sps.pearsonr(gaps["x"], gaps["gap"], alternative="greater")
    slope = float(np.polyfit(gaps["x"], gaps["gap"], 1)[0])
    return {"gamma": gamma, "robots": len(gaps), "r": float(r.statistic), "p": float(r.pvalue),
            "slope": slope}


def _final_q(log) -> dict[int, np.ndarray]:
    q = log.q_snapshots
    q = q[q["time_s"] == q["time_s"].max()]
    out = {}
    for robot, sub in q[q["state"] >= 0].groupby("robot"):
        table = np.zeros((2, 2))
        table[sub["state"].to_numpy(int), sub["action"].to_numpy(int)] = sub["q"].to_numpy(float)
        out[int(robot)] = table
    return out


def _typical_robots(result) -> tuple[int, list[int]]:
    """Trial 0's robots of different end-of-trial policy classes (at most three)."""
    pol = policies.greedy_policies(result.logs["base"][:1], float("inf"))
    chosen, seen = [], set()
    for robot, policy in pol[["robot", "policy"]].itertuples(index=False):
        if policy not in seen:
            chosen.append(int(robot))
            seen.add(policy)
    return 0, chosen[:3]


@timed
def run(ctx: Context) -> CheckResult:
    """Census, update counts against the time constant, Q trajectories, the vacancy."""

    claims, tables, figures = [], {}, {}
    notes = [learning_note(), *quick_note(ctx)]
    for label, parameters, seed in parameter_sets(ctx, selection="epsilon"):
        base = experiment(ctx, "base", parameters, seed)
        vac = experiment(ctx, "vacancy", parameters, seed)
        spec = learner_of(base)
        tag = "" if parameters == "paper" else f" [{label}]"
        suffix = "" if parameters == "paper" else label_suffix(label)
        census = base.census["base"]
        end = census["time_h"].max()
        at_end = census[census["time_h"] == end].set_index("policy")["robots"]
        total = int(at_end.get("total", 0))
        dedicated = int(sum(v for k, v in at_end.items() if str(k).startswith("dedicated-")))
        unchanged = int(at_end.get("unchanged", 0))
        claims.append(Claim(
            "§4.5" + tag, "robots consistently learned policies dedicated to a single circuit",
            "consistently dedicated", f"{dedicated} of {total} greedy policies dedicated at "
            f"{end:g} h ({100 * dedicated / max(total, 1):.0f} %)",
            ">= 90 % of the robots' greedy policies dedicated at the end of the base trials",
            "pass" if dedicated >= 0.9 * total else "fail", must_hold=parameters == "paper"))
        claims.append(Claim(
            "§4.4" + tag, "greedy policies that still equal the argmax of the initial table",
            "-", f"{unchanged} of {total} at {end:g} h", "reported, no criterion", "info",
            must_hold=False))
        upd = update_table(base.logs["base"], spec)
        tables[f"update_counts{suffix}"] = upd
        rate = explored_rate(base.logs["base"])
        need = updates_needed(spec)
        claims.append(Claim(
            "§4.4" + tag, "how fast the explored action learns: its updates per hour in a "
            "robot's main state, against the updates it needs (docs/learning.md)", "-",
            f"median {rate:.2f} updates per hour; about {need:.0f} needed "
            f"(ln({relative_gap(spec.gamma):.4f})/ln(1-α), α = {spec.alpha:g}): predicted "
            f"onset {need / rate:.0f} h"
            if rate > 0 else "no explored updates", "reported, no criterion", "info",
            must_hold=False))
        resp = vacancy_response(base.logs["base"], vac.logs["vacancy"])
        tables[f"vacancy_response{suffix}"] = resp
        turned = int((resp["policy_at_end"] != "dedicated-low").sum()) if len(resp) else 0
        claims.append(Claim(
            "§6.1 (Table 2)" + tag, "robots dedicated to the low circuit at the breakdown that no "
            "longer are at the end", "a low-circuit robot fills the vacancy",
            f"{turned} of {len(resp)}; mean Q(low,high) - Q(low,low) "
            f"{resp['gap_at_breakdown'].mean():.3g} -> {resp['gap_at_end'].mean():.3g} after a "
            f"mean {resp['updates_low_to_high'].mean():.1f} updates" if len(resp) else "no such robot",
            "reported, no criterion", "info", must_hold=False))
        if parameters == "paper":
            trial, robots = _typical_robots(base)
            fig = policies.q_trajectory_figure(
                base.logs["base"][trial], robots,
                title=f"Q-values of robots of trial {trial} (solid: stay on the circuit; "
                      f"dashed: switch), γ = {spec.gamma:g}")
            figures["Q-value trajectories of typical robots (paper's parameters)"] = (
                ctx.save_figure(fig, "learning_q_trajectories"))
            fig = policies.census_figure(base.census | vac.census, title="Greedy policies")
            figures["Policy census, base and vacancy (paper's parameters)"] = ctx.save_figure(
                fig, "learning_policy_census")
            tables["policy_census"] = pd.concat(
                [c.assign(run=r) for r, c in (base.census | vac.census).items()], ignore_index=True)
            notes.append(
                f"What limits learning is the explored action: it is taken with probability "
                f"ε/|A| of its state's decisions, {rate:.2f} times per hour in a robot's main "
                f"state here, and must be updated about {need:.0f} times (ln(gap)/ln(1 - α)) "
                f"before its estimate is within the true gap between staying and switching "
                f"({100 * relative_gap(spec.gamma):.2g} % of the value), so a robot keeps its "
                f"initial table's argmax for about "
                f"{need / rate:.0f} h. The greedy action's own time constant 1/(α(1-γ)) = "
                f"{_time_constant(spec):.0f} updates is reached in a few hours. The learning "
                "curves of Tables 1-3 measure the onset (docs/learning.md derives both).")
    figures.update(_sweep_figure(ctx, tables))
    corr = [utility_correlation(ctx, g) for g in (0.95, 0.0)]
    tables["utility_correlation"] = pd.DataFrame(corr)
    paper_gamma, myopic = corr
    holds = paper_gamma["p"] < 0.10 and paper_gamma["r"] > 0
    for c, required in ((paper_gamma, True), (myopic, False)):
        claims.append(Claim(
            f"§4.5 (γ = {c['gamma']:g})",
            "the difference in estimated task utility correlates with (w_h - w_l) / p̄",
            "correlates", f"Pearson r = {c['r']:.2f} over {c['robots']} robots, one-sided "
            f"p = {c['p']:.3g}, slope {c['slope']:.3g}",
            "r > 0 at 90 % (heterogeneous robots, ε-greedy 0.1 so both actions are learned)",
            ("pass" if c["p"] < 0.10 and c["r"] > 0 else "fail") if required else "info",
            must_hold=required))
    if not holds and myopic["p"] < 0.10 and myopic["r"] > 0:
        claims.append(Claim(
            "§4.5", "the utility difference is (w_h - w_l) / p̄", "holds for the paper's learner",
            f"holds for γ = 0 (r = {myopic['r']:.2f}) but not for the paper's γ = 0.95 "
            f"(r = {paper_gamma['r']:.2f}, p = {paper_gamma['p']:.2g}): with discounting the "
            "Q-values are discounted sums that bootstrap on the greedy action, not rewards",
            "the correlation at γ = 0 and at γ = 0.95", "erratum", must_hold=False))
    return CheckResult(NAME, TITLE, claims, tables=tables, figures=figures, notes=notes)


def _sweep_figure(ctx: Context, tables: dict) -> dict[str, str]:
    """The shipped vacancy-chain sweep's per-point table and heatmaps (docs/learning.md).

    The sweep takes about forty minutes on two cores, so the report shows its stored
    summary (``models/sweeps/vacancy_chains_points.csv`` and ``_heatmaps.png``, both
    written by ``tavc results``) rather than running it.
    """
    import shutil

    from tavc_sched.model import model_path

    points = Path(model_path("sweeps/vacancy_chains_points.csv"))
    heatmaps = Path(model_path("sweeps/vacancy_chains_heatmaps.png"))
    if not points.is_file():
        return {}
    tables["vacancy_chain_sweep"] = pd.read_csv(points)
    if not heatmaps.is_file():
        return {}
    out = ctx.figure_path("learning_vacancy_chain_sweep")
    shutil.copyfile(heatmaps, out)
    return {"The vacancy-chain sweep over gamma, epsilon, its reading, the Q-init scale and "
            "the training horizon (calibration seeds; *: learning effect, boxed: predicted "
            "state above its runner-up, both paired and Benjamini-Hochberg-corrected over the "
            "points, 10 %)": str(out.relative_to(ctx.out))}


def learner_of(result):
    """The learner spec the base run actually used (from its trial log's meta)."""
    from tavc_sched.simulation.scenario import LearnerSpec

    meta = result.logs["base"][0].meta["learner"]
    keys = {"selection", "epsilon", "tau", "alpha", "gamma", "reward_scale"}
    return LearnerSpec(q_init=tuple(meta["q_init"]), **{k: meta[k] for k in keys if k in meta})


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
