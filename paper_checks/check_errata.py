"""The paper's internal errors (DESIGN.md), each shown with the computation that reveals it."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from paper_checks import paper_data as P
from paper_checks._framework import CheckResult, Claim, Context, timed
from paper_checks._games import cost_game, profile_label
from tavc_sched.games.pure import pure_equilibria
from tavc_sched.model import load_problem, model_path

NAME = "errata"
TITLE = "The paper's internal errors, with evidence"


def _erratum(source: str, statement: str, paper: str, ours: str, criterion: str, confirmed: bool) -> Claim:
    # An erratum that does not reproduce is a failure of our reading, not of the paper.
    return Claim(source, statement, paper, ours, criterion, "erratum" if confirmed else "fail")


def _table1_label() -> Claim:
    h, l_ = (int(x) for x in P.TABLE1_PRINTED_LABELS[-1].split(":"))
    return _erratum(
        "Table 1",
        "last column labelled 6:1",
        "6:1",
        f"h + l = {h + l_} robots, but there are 6; the column's T = 1.6 % = 100/64 is the 6:0 share",
        "h + l = 6",
        h + l_ != 6 and math.isclose(100 / 2**6, 1.5625) and P.TABLE1["T"][-1] == 1.6,
    )


def _eq12_fraction() -> Claim:
    m, n = 6, 3
    value = math.comb(m, n) / 2**m  # Eq. 12 as printed: m! / (n! (m - n)! 2^m)
    printed = P.TABLE1["T"][3]
    return _erratum(
        "Eq. 12",
        "Eq. 12 gives a fraction; the T rows are percentages",
        f"T(3:3) = {printed}",
        f"Eq. 12 gives {value:.4f}; 100 x that = {100 * value:.2f}",
        "printed T = 100 x Eq. 12",
        abs(100 * value - printed) < 0.06 and value < 1,
    )


def _eq14_vs_table5() -> tuple[Claim, pd.DataFrame]:
    g5, g14 = cost_game("table5"), cost_game("eq14")
    ne5 = [profile_label(g5, p) for p in pure_equilibria(g5)]
    ne14 = [profile_label(g14, p) for p in pure_equilibria(g14)]
    rows = [
        {
            "allocation": profile_label(g5, p),
            "table5": "/".join(f"{v:g}" for v in g5.payoff(p)),
            "eq14_as_printed": "/".join(f"{v:g}" for v in g14.payoff(p)),
        }
        for p in g5.profiles()
    ]
    claim = _erratum(
        "Eq. 14 vs Table 5",
        "Eq. 14 as printed swaps Table 5's off-diagonal; Table 5 governs",
        "Table 5: [k1, k2] -> 5/2, a prisoner's dilemma",
        f"Eq. 14 gives [k1, k2] -> {rows[1]['eq14_as_printed']}; pure equilibria: Table 5 {ne5}, Eq. 14 {ne14}",
        "the two give different equilibria",
        ne5 == ["[k2, k2]"] and ne14 == ["[k1, k1]"],
    )
    return claim, pd.DataFrame(rows)


def _table6_roles() -> Claim:
    g = cost_game("table6")
    # m1's best response to m2's class: does m1 follow m2 (same class) or avoid it?
    m1_follows = all(int(np.argmin(g.payoffs[0][:, c])) == c for c in range(2))
    m2_avoids = all(int(np.argmin(g.payoffs[1][r, :])) != r for r in range(2))
    return _erratum(
        "Table 6 text",
        "text: m1 wants to be alone, m2 wants to follow",
        "m1 alone, m2 follows",
        f"as processing times m1 follows: {m1_follows}; m2 avoids: {m2_avoids}; pure equilibria: {pure_equilibria(g)}",
        "best responses of the cost matrix",
        m1_follows and m2_avoids and not pure_equilibria(g),
    )


def _sixteen_states() -> Claim:
    n = (3 + 1) * (3 + 1)
    return _erratum(
        "§6.2",
        "'fifteen possible system states' for three fast and three slow robots",
        str(P.TABLE4["states_claimed_in_text"]),
        f"(3 + 1) x (3 + 1) = {n}; Table 4 lists {len(P.TABLE4['states'])}",
        "count of f:s pairs",
        n == 16 != P.TABLE4["states_claimed_in_text"],
    )


def _table4_reference() -> tuple[Claim, Claim, pd.DataFrame]:
    t4 = pd.DataFrame(
        {k: P.TABLE4[k] for k in ("states", "tavc_mu", "random_mu", "T", "diff", "rel_diff")}
    )
    t4["mu_a_minus_T"] = t4.tavc_mu - t4["T"]
    t4["mu_a_minus_mu_r"] = t4.tavc_mu - t4.random_mu
    fits_t = int((abs(t4["diff"] - t4.mu_a_minus_T) < 0.051).sum())
    fits_r = int((abs(t4["diff"] - t4.mu_a_minus_mu_r) < 0.051).sum())
    ref = _erratum(
        "Table 4 caption",
        "last two columns are against mu_r",
        "mu_a - mu_r",
        f"the printed difference equals mu_a - T in {fits_t} of 16 rows, mu_a - mu_r in {fits_r}; "
        f"2:1: 19.4 - 14.1 = {19.4 - 14.1:.1f}, 19.4 - 15.7 = {19.4 - 15.7:.1f}",
        "which reference reproduces the printed column",
        fits_t > fits_r and fits_t >= 14,
    )
    best = t4.loc[t4.rel_diff.idxmax(), "states"]
    opt = _erratum(
        "§6.2",
        "0:3 is the optimal state and stands out in Fig. 9b",
        P.TABLE4["optimal_state_claimed_in_text"],
        f"largest printed relative increase is at {best} ({t4.rel_diff.max():+.2f}); 0:3 has "
        f"{t4.set_index('states').loc['0:3', 'rel_diff']:+.2f}. Fast robots on the high-value circuit is 3:0",
        "argmax of the printed relative increase",
        best == "3:0",
    )
    return ref, opt, t4


def _section72_total() -> Claim:
    t5 = load_problem(model_path("paper/table5.toml"))
    total = sum(t5.class_time(0, j, (0, 0)) for j in range(2))
    return _erratum(
        "§7.2",
        "[k1, k1] has 'minimal total average processing time 4'",
        str(P.SECTION_7_2_MINIMAL_TOTAL_AVERAGE),
        f"[k1, k1] totals {total:g} (average {total / 2:g}); [k2, k2] totals 8",
        "sum of Table 5's [k1, k1] entries",
        total != P.SECTION_7_2_MINIMAL_TOTAL_AVERAGE,
    )


def _table4_significance() -> tuple[Claim, pd.DataFrame]:
    """§6.2 calls the increase at the optimal state significant; Table 4's own figures say not.

    The text's optimal state is 0:3 (an erratum above: it is 3:0). At 3:0 the table gives
    TAVC 2.7 +- 4.1 against random 1.7 +- 0.6, 15 trials each. Student's t from those
    summary figures: pooled s = sqrt((4.1^2 + 0.6^2) / 2) = 2.93, standard error
    2.93 sqrt(2/15) = 1.07, t = 1.0 / 1.07 = 0.93 on 28 degrees of freedom, one-sided
    p = 0.18: not significant at 90 %. At 0:3 as printed the time *falls* (0.5 +- 0.7
    against 2.0 +- 1.1).
    """
    from scipy import stats as sps

    n = int(P.TABLE4["trials"])
    rows = []
    for state in ("3:0", "0:3"):
        i = P.TABLE4["states"].index(state)
        a, sa = P.TABLE4["tavc_mu"][i], P.TABLE4["tavc_sd"][i]
        r, sr = P.TABLE4["random_mu"][i], P.TABLE4["random_sd"][i]
        res = sps.ttest_ind_from_stats(a, sa, n, r, sr, n, equal_var=True, alternative="greater")
        rows.append({"state": state, "tavc_mean": a, "tavc_sd": sa, "random_mean": r,
                     "random_sd": sr, "trials": n, "t": float(res.statistic),
                     "p_one_sided": float(res.pvalue)})
    frame = pd.DataFrame(rows)
    p30 = float(frame.loc[frame.state == "3:0", "p_one_sided"].iloc[0])
    t30 = float(frame.loc[frame.state == "3:0", "t"].iloc[0])
    claim = _erratum(
        "§6.2 / Table 4",
        "the increase in time at the optimal state is statistically significant",
        "significant (15 trials)",
        f"Table 4's own 3:0 figures, 2.7 +- 4.1 vs 1.7 +- 0.6, n = {n}: Student's t = {t30:.2f}, "
        f"one-sided p = {p30:.2f}; at 0:3 as printed the time falls",
        "Student's t from the table's figures, 90 %",
        p30 >= 0.10,
    )
    return claim, frame


@timed
def run(ctx: Context) -> CheckResult:
    """Every erratum of DESIGN.md with the computation that shows it."""
    eq14, eq14_table = _eq14_vs_table5()
    ref, opt, t4 = _table4_reference()
    claims = [
        _table1_label(),
        _eq12_fraction(),
        eq14,
        _table6_roles(),
        _sixteen_states(),
        opt,
        ref,
        _section72_total(),
    ]
    significance, sig_table = _table4_significance()
    claims.append(significance)
    return CheckResult(
        NAME, TITLE, claims, tables={"eq14_vs_table5": eq14_table, "table4_reference": t4,
                                     "table4_significance": sig_table}
    )


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
