"""Paper §4.2-§4.4 and §5.3: slot values, Eqs. 4, 5, 9, 10, 11 and the vacancy predictions.

On the shipped calibration ``models/teaching/circuits_cn.toml`` (two identical circuits,
w = 2200 / 2000, traversal times 55, 58, 63, 72, 85, 101 s for 1..6 robots):

* the slot-optimal allocation of six robots is 3:3 (the paper's designed initial
  allocation), and it is also the only equilibrium of average-reward learners;
* Eqs. 10 and 11 hold (t[4] / t[3] = 72 / 63 > 1.1 = w1 / w2), and the LP range of
  w1 / w2 that keeps 3:3 an equilibrium contains the paper's 1.1;
* removing a high-circuit robot creates a vacancy that a low-circuit robot fills (3:2),
  removing a low-circuit robot creates none (3:2 stays) — §6.1's two breakdown runs;
* Eq. 9 holds in aggregate only: each robot earns the average ``w c / n``, not its slot.

A synergy example shows greedy slot filling failing where the dynamic programme does not,
and one where learners' equilibrium is worse than the slot optimum (price of anarchy).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from paper_checks import paper_data as P
from paper_checks._framework import CheckResult, Claim, Context, timed, verdict
from tavc_sched.games.from_problem import frequencies_of, game_from_problem
from tavc_sched.games.rewards import eq10, eq11, ratio_range
from tavc_sched.games.slots import (
    average_rewards,
    dp_allocation,
    greedy_allocation,
    slot_report,
    slot_values,
)
from tavc_sched.games.vacancy import predict_vacancy
from tavc_sched.model import load_problem, model_path

NAME = "slots"
TITLE = "Slot values, Eqs. 4-5 and 9-11, and vacancy predictions (§4, §5.3, §6.1)"


def _state(c) -> str:
    return ":".join(str(x) for x in c)


@timed
def run(ctx: Context) -> CheckResult:
    """Slot-value predictions on the shipped two-circuit calibration."""
    problem = load_problem(model_path("teaching/circuits_cn.toml"))
    c = frequencies_of(problem)
    w = problem.values
    t = np.asarray(problem.interaction.times, float)  # hours per traversal, t[k, n-1]
    rep = slot_report(c, w, 6)
    claims: list[Claim] = []
    ratio = float(w[0] / w[1])
    claims.append(Claim(
        "§5.3", "values 2200 / 2000 (w1 / w2 = 1.1)", f"{P.VALUES['high']:g} / {P.VALUES['low']:g}",
        f"{w[0]:g} / {w[1]:g}", "equal", verdict(w.tolist() == [P.VALUES["high"], P.VALUES["low"]])))
    claims.append(Claim(
        "§4.2", "slot-optimal allocation of 6 robots (greedy: slot values decrease)", "3:3",
        f"{_state(rep.optimum.counts)} (T = {rep.optimum.throughput:.1f} value/h, method {rep.optimum.method})",
        "3:3", verdict(rep.optimum.counts == (3, 3))))
    claims.append(Claim(
        "§4.4", "average-reward learners settle at the slot optimum", "3:3 (designed)",
        ", ".join(_state(e.counts) for e in rep.equilibria) + f"; price of anarchy {rep.price_of_anarchy:.4f}",
        "equilibria = [3:3]", verdict([e.counts for e in rep.equilibria] == [(3, 3)])))
    e10 = eq10(t, w)
    e11 = eq11(t, w, preferred=0)
    claims.append(Claim(
        "Eq. 10", "4th robot on a circuit earns less than the 3rd on any circuit", "holds (by design)",
        "; ".join(f"{x.name}: {x.lhs:.0f} < {x.rhs:.0f}" for x in e10), "all hold",
        verdict(all(x.holds for x in e10))))
    claims.append(Claim(
        "Eq. 11", "3rd slot of the high circuit beats the 3rd of the low", "holds (by design)",
        "; ".join(f"{x.name}: {x.lhs:.0f} < {x.rhs:.0f}" for x in e11), "all hold",
        verdict(all(x.holds for x in e11))))
    rate = game_from_problem(problem, "reward", values=np.ones(2))
    rr = ratio_range(rate, (0, 0, 0, 1, 1, 1))
    bounds = f"[t3/t4, t4/t3] = [{t[0, 2] / t[0, 3]:.4f}, {t[0, 3] / t[0, 2]:.4f}]"
    claims.append(Claim(
        "§5.3", "w1 / w2 = 1.1 keeps 3:3 an equilibrium (reward-design LP)", "1.1",
        f"no feasible w1/w2 ({bounds})" if rr is None
        else f"feasible w1/w2 in [{rr[0]:.4f}, {rr[1]:.4f}] (= {bounds})",
        "1.1 inside the range", verdict(rr is not None and rr[0] < ratio < rr[1])))
    high = predict_vacancy(c, w, (3, 3), 0)
    low = predict_vacancy(c, w, (3, 3), 1)
    names = [k.name for k in problem.classes]
    claims.append(Claim(
        "§6.1", "removing a high-circuit robot creates a vacancy, filled from the low circuit",
        "vacancy; a low robot moves to high (3:2)",
        f"freed slot {high.freed_slot_value:.0f} > least occupied {high.least_occupied_slot_value:.0f}: "
        f"vacancy {high.vacancy}; chain {[f'{names[a]}->{names[b]}' for a, b in high.optimal_moves]}; "
        f"optimum {_state(high.optimal)}, learners {_state(high.equilibrium)}",
        "vacancy, one low->high move, 3:2", verdict(high.vacancy and high.optimal_moves == [(1, 0)]
                                                   and high.optimal == (3, 2) and high.equilibrium == (3, 2))))
    claims.append(Claim(
        "§6.1", "removing a low-circuit robot creates no vacancy", "no vacancy (3:2 stays)",
        f"freed slot {low.freed_slot_value:.0f} < least occupied {low.least_occupied_slot_value:.0f}: "
        f"vacancy {low.vacancy}; optimum {_state(low.optimal)}, learners {_state(low.equilibrium)}",
        "no vacancy, no moves", verdict(not low.vacancy and low.optimal_moves == [] and low.equilibrium_moves == [])))
    # Eq. 9: T_i = sum_j s_ij = w_i c_i,n = n * (w_i c_i,n / n): aggregate identity only.
    s = slot_values(c, w)
    a = average_rewards(c, w)
    n = 3
    t_sum = float(s[0, 1 : n + 1].sum())
    t_avg = float(n * a[0, n])
    claims.append(Claim(
        "Eq. 9", "class throughput = sum of slot values = sum of robots' average rewards", "identity",
        f"sum s = {t_sum:.2f}, w c = {w[0] * c[0, n]:.2f}, n x avg reward = {t_avg:.2f}; "
        f"but the 3rd robot's slot {s[0, 3]:.0f} != its reward {a[0, 3]:.0f}",
        "aggregate equal; per-robot reward = average, not slot",
        verdict(np.isclose(t_sum, t_avg) and np.isclose(t_sum, w[0] * c[0, n]) and not np.isclose(s[0, 3], a[0, 3]))))
    # Synergy: greedy is not optimal; and an equilibrium below the optimum.
    syn = np.array([[0, 1.0, 3.0], [0, 1.5, 2.0]])
    g_, d_ = greedy_allocation(syn, [1, 1], 2), dp_allocation(syn, [1, 1], 2)
    claims.append(Claim(
        "§4.2", "greedy slot filling is optimal only when slot values decrease", "(stated)",
        f"synergy c = {syn[:, 1:].tolist()}: greedy {_state(g_.counts)} T = {g_.throughput:g}, "
        f"DP {_state(d_.counts)} T = {d_.throughput:g}", "DP > greedy here",
        verdict(d_.throughput > g_.throughput)))
    poa = slot_report(np.array([[0, 3.0, 4.0], [0, 1.9, 2.0]]), [1, 1], 2)
    claims.append(Claim(
        "DESIGN", "equilibrium is not slot optimality", "(not in the paper)",
        f"c = [[3, 4], [1.9, 2]]: optimum {_state(poa.optimum.counts)} T = {poa.optimum.throughput:g}, "
        f"learners {', '.join(_state(e.counts) for e in poa.equilibria)} T = {poa.equilibria[0].throughput:g}, "
        f"PoA {poa.price_of_anarchy:.3f}", "info", "info", must_hold=False))
    table = pd.DataFrame([
        {"class": names[k], "n": j, "c_per_h": c[k, j], "slot_value": s[k, j], "average_reward": a[k, j]}
        for k in range(2) for j in range(1, c.shape[1])
    ])
    notes = [
        "Times in hours (c in completions per hour); rewards w/t in value per hour. The vacancy test compares "
        "the freed slot with the least valuable last-filled slot of another class.",
    ]
    return CheckResult(NAME, TITLE, claims, tables={"slots": table}, notes=notes)


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
