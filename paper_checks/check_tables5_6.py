"""Paper §7.2, Tables 5 and 6 and Eq. 14: optimality and stability as game theory.

Table 5 read as processing times (costs): a prisoner's dilemma whose only equilibrium
[k2, k2] (total time 8) is worse than [k1, k1] (total 6), and which perturbed best
response (ε-greedy-like revision) spends most of its time in for ε < 0.5. Table 6: no
pure equilibrium; the better-response graph is one closed cycle through all four
profiles; the mixed equilibrium is (1/2, 1/2) for both robots. Eq. 14 as printed
conflicts with Table 5 (DESIGN.md: Table 5 governs); the errata check reports it.
"""

from __future__ import annotations

import networkx as nx
import pandas as pd

from paper_checks import paper_data as P
from paper_checks._framework import CheckResult, Claim, Context, timed, verdict
from paper_checks._games import cost_game, profile_label
from tavc_sched.games.bimatrix import all_equilibria
from tavc_sched.games.classify import classify
from tavc_sched.games.congestion import congestion_structure
from tavc_sched.games.dynamics import by_counts, stationary_distribution, stochastically_stable
from tavc_sched.games.from_problem import game_from_problem
from tavc_sched.games.pure import pure_equilibria
from tavc_sched.games.response_graph import response_graph, sink_components
from tavc_sched.games.welfare import welfare_report
from tavc_sched.model import load_problem, model_path

NAME = "tables5_6"
TITLE = "Tables 5 and 6 (§7.2): prisoner's dilemma and an unstable game"

EPSILONS = (0.05, 0.1, 0.2, 0.3, 0.4, 0.49)


def _table5(ctx: Context) -> tuple[list[Claim], dict[str, pd.DataFrame], list[str]]:
    g = cost_game("table5")
    printed = {k: tuple(v) for k, v in P.TABLE5.items()}
    ours = {profile_label(g, p): g.payoff(p) for p in g.profiles()}
    eqs = pure_equilibria(g)
    rep = welfare_report(g)
    cl = classify(g)
    claims = [
        Claim("Table 5", "model file reproduces the printed matrix", str(printed), str(ours), "equal",
              verdict(ours == {k: tuple(float(x) for x in v) for k, v in printed.items()})),
        Claim("Table 5", "unique pure equilibrium (robots defect to k2)", "[k2, k2]",
              ", ".join(profile_label(g, p) for p in eqs), "exactly [k2, k2]", verdict(eqs == [(1, 1)])),
        Claim("Table 5", "total processing time at the equilibrium", "8 (4 + 4)",
              f"{rep.worst_equilibrium:g}", "= 8", verdict(rep.worst_equilibrium == 8)),
        Claim("§7.2", "optimal allocation [k1, k1], total time 6", "[k1, k1]",
              f"{', '.join(profile_label(g, p) for p in rep.optimal_profiles)} total {rep.optimum:g}",
              "[k1, k1] only, total 6", verdict(rep.optimal_profiles == [(0, 0)] and rep.optimum == 6)),
        Claim("§7.2", "a prisoner's dilemma", "prisoner's dilemma",
              f"labels: {', '.join(cl.labels)}",
              "every equilibrium Pareto-dominated by a non-equilibrium profile",
              verdict("prisoners_dilemma" in cl.labels)),
        Claim("§7.2", "price of anarchy (cost reading)", "not given", f"{rep.price_of_anarchy:.4f} (= 8/6)",
              "info", "info", must_hold=False),
    ]
    rows = []
    for eps in EPSILONS:
        counts = by_counts(g, stationary_distribution(g, eps))
        for state, share in counts.items():
            rows.append({"epsilon": eps, "state_k1:k2": state, "share": share})
        # [k2, k2] is the only profile with no robot on k1 and two on k2.
        rows.append({"epsilon": eps, "state_k1:k2": "[k2, k2]", "share": counts["0:2"]})
    df = pd.DataFrame(rows)
    shares = df[df["state_k1:k2"] == "[k2, k2]"]["share"]
    claims.append(Claim(
        "§7.2", "with ε < 0.5 exploration the robots spend most time in [k2, k2]",
        "most of the time", f"share of [k2, k2] for ε in {list(EPSILONS)}: "
        + ", ".join(f"{s:.3f}" for s in shares), "> 0.5 for every ε < 0.5", verdict(bool((shares > 0.5).all())),
    ))
    ss = stochastically_stable(g)
    claims.append(Claim("§7.2", "[k1, k1] is not returned to (stochastic stability)", "[k2, k2] persists",
                        f"stochastically stable: {', '.join(profile_label(g, p) for p in ss.stable)}",
                        "only [k2, k2]", verdict(ss.stable == [(1, 1)])))
    # Table 5 read as reward rates 1/g instead: the throughput optimum moves.
    rg = game_from_problem(load_problem(model_path("paper/table5.toml")), "reward")
    rr = welfare_report(rg)
    notes = [
        "Read as reward rates w/g (Eq. 8, w = 1) instead of times, Table 5's throughput optimum is "
        + ", ".join(profile_label(rg, p) for p in rr.optimal_profiles)
        + f" (1/5 + 1/2 = {rr.optimum:.3f} > 2/3 at [k1, k1]); the equilibrium is still [k2, k2] "
        f"and the price of anarchy {rr.price_of_anarchy:.3f}. The paper's 'optimal' is total time.",
        "Perturbed best response: one uniformly chosen robot revises; best reply w.p. 1 - ε, "
        "uniform class w.p. ε (ε-greedy-like); exact stationary distribution by a sparse solve.",
    ]
    return claims, {"table5_stationary": df}, notes


def _table6() -> tuple[list[Claim], list[str]]:
    g = cost_game("table6")
    eqs = pure_equilibria(g)
    sc = sink_components(g)
    G = response_graph(g)
    loops = []
    for comp in sc.cycles:  # show one directed cycle of each closed component, in order
        arcs = nx.find_cycle(G.subgraph(comp), source=comp[0])
        loops.append(" -> ".join(profile_label(g, a) for a, _ in arcs)
                     + f" -> {profile_label(g, arcs[0][0])}")
    mixed = all_equilibria(g)
    half = ((0.5, 0.5), (0.5, 0.5))
    got = [tuple(tuple(float(x) for x in s) for s in e.strategies) for e in mixed.extreme]
    cs = congestion_structure(g)
    claims = [
        Claim("Table 6", "no (pure) Nash equilibrium", "none",
              ", ".join(profile_label(g, p) for p in eqs) or "none",
              "no pure equilibrium", verdict(eqs == [])),
        Claim("Table 6", "a constant state of change", "never settles",
              "closed cycle: " + "; ".join(loops),
              "one sink SCC containing all four profiles",
              verdict(len(sc.cycles) == 1 and len(sc.cycles[0]) == 4)),
        Claim("Table 6", "mixed equilibrium", "(not given)", f"{got}", "(1/2, 1/2) for both, unique",
              verdict(got == [half])),
        Claim("Table 6", "why no equilibrium (Milchtaich 1996)", "synergy needed",
              cs.reason, "player-specific congestion game, not monotone in load",
              verdict(cs.kind == "player_specific" and not cs.monotone)),
    ]
    notes = ["Table 6 (times): m1 is faster with company (4 -> 2) and m2 alone (2 -> 1); the paper's text "
             "names the opposite roles (see the errata check). Count-based games whose payoffs fall with "
             "load always have a pure equilibrium (Rosenthal 1973 for identical robots, Milchtaich 1996 "
             "for player-specific ones), so an unstable game needs synergy, as here."]
    return claims, notes


def _figures(ctx: Context) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tavc_sched.games.response_graph import draw_response_graph

    out = {}
    for name in ("table5", "table6"):
        fig, ax = plt.subplots(figsize=(6, 5))
        draw_response_graph(cost_game(name), "better", ax)
        ax.set_title(f"{name}: better-response graph (processing times)")
        out[f"{name}_response_graph"] = str(ctx.out / ctx.save_figure(
            fig, f"{NAME}_{name}_response", dpi=110))
    return out


def _played(ctx: Context) -> tuple[list[Claim], pd.DataFrame]:
    """Tables 5 and 6 played in continuous time by the paper's Q-learners (epsilon 0.1)."""
    from tavc_sched.simulation.play import play

    trials, completions = (4, 10_000) if ctx.quick else (10, 20_000)
    frames = {}
    for name in ("table5", "table6"):
        problem = load_problem(model_path(f"paper/{name}.toml"))
        shares = [play(problem, completions=completions, rng=[ctx.seed, t]).shares for t in range(trials)]
        frames[name] = pd.concat(shares, axis=1).fillna(0.0)
    mean5 = frames["table5"].mean(axis=1)
    mean6 = frames["table6"].mean(axis=1)
    modal_trials = int((frames["table5"].idxmax(axis=0) == "[k2, k2]").sum())
    claims = [
        Claim("§7.2 (played)", "TAVC learners settle on [k2, k2] in Table 5", "[k2, k2]",
              f"mean share {mean5['[k2, k2]']:.1f} % (modal in {modal_trials} of {trials} trials); "
              f"[k1, k1] {mean5.get('[k1, k1]', 0.0):.1f} %",
              "[k2, k2] has the largest mean share", verdict(mean5.idxmax() == "[k2, k2]")),
        Claim("§7.2 (played)", "TAVC learners never settle in Table 6", "constant change",
              f"largest mean share {mean6.max():.1f} % ({mean6.idxmax()}), largest in any trial "
              f"{frames['table6'].to_numpy().max():.1f} %",
              "no allocation holds half the time in any trial", verdict(frames["table6"].to_numpy().max() < 50.0)),
    ]
    table = pd.DataFrame({"allocation": mean5.index.union(mean6.index)})
    table["table5_mean_pct"] = [float(mean5.get(a, 0.0)) for a in table.allocation]
    table["table6_mean_pct"] = [float(mean6.get(a, 0.0)) for a in table.allocation]
    return claims, table


@timed
def run(ctx: Context) -> CheckResult:
    """Tables 5 and 6: equilibria, optimum, dilemma, cycles, mixed equilibrium."""
    c5, tables, notes5 = _table5(ctx)
    c6, notes6 = _table6()
    cp, tp = _played(ctx)
    tables["played_by_tavc"] = tp
    return CheckResult(NAME, TITLE, c5 + c6 + cp, tables=tables, figures=_figures(ctx),
                       notes=notes5 + notes6)


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
