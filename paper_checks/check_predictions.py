"""The model's predictions against what the learners did.

The slot-value model (Eqs. 4-5) and the average-reward game predict, from ``c[k, n]``,
the allocation of six robots and whether a breakdown creates a vacancy; perturbed best
response predicts a whole state-time distribution. Both ``c`` from the analytic queueing
model (MVA) and ``c`` measured in the base experiment's runs are used.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from paper_checks._experiments import experiment, mean_share, quick_note
from paper_checks._framework import CheckResult, Claim, Context, timed, verdict
from tavc_sched.games import (
    by_counts,
    count_game,
    predict_vacancy,
    slot_report,
    stationary_distribution,
)
from tavc_sched.games.slots import average_rewards
from tavc_sched.model import model_path
from tavc_sched.simulation.analysis.metrics import (
    measured_completion_frequencies,
    modal_state,
    total_variation,
)
from tavc_sched.simulation.scenario import load_scenario
from tavc_sched.simulation.theory.queueing_model import completion_frequencies

NAME = "predictions"
TITLE = "Slot-value model and game predictions vs the learners (base, vacancy, no vacancy)"

#: The paper's ε: the perturbed best-response chain revises with the same exploration.
EPSILON = 0.1


def _label(counts) -> str:
    return ":".join(str(int(x)) for x in counts)


def pbr_distribution(c: np.ndarray, w, n: int) -> dict[str, float]:
    """Perturbed best response on the average-reward game, in percent per h:l state."""
    game = count_game(average_rewards(c[:, : n + 1], w))
    return {k: 100 * v for k, v in by_counts(game, stationary_distribution(game, EPSILON)).items()}


@timed
def run(ctx: Context) -> CheckResult:
    """Predicted allocations and distributions beside the measured ones."""
    scenario = load_scenario(model_path("scenarios/paper_base.toml"))
    w = [circ.value for circ in scenario.circuits]
    base, vac, novac = (experiment(ctx, e) for e in ("base", "vacancy", "no-vacancy"))
    a, b = base.windows["base"]
    sources = {
        "MVA": completion_frequencies(scenario, 6),
        "measured": measured_completion_frequencies(base.logs["base"], start_h=a, end_h=b, max_robots=6),
    }
    claims, rows = [], []
    learned = {run: modal_state(r.run_table(run)) for run, r in (("base", base), ("vacancy", vac), ("no-vacancy", novac))}
    for source, c in sources.items():
        if not np.all(np.isfinite(c[:, 1:])) or np.any(c[:, 1:] <= 0):
            claims.append(Claim("§4.2", f"prediction from {source} c[k, n]", "-",
                                "c[k, n] not measured for every n (a circuit never held that many robots)",
                                "finite c", "info", must_hold=False))
            continue
        # The paper's claim is about its estimated times (our MVA); measured c is a cross-check.
        required = source == "MVA"
        report = slot_report(c, w, 6)
        high = predict_vacancy(c, w, report.optimum.counts, 0)
        low = predict_vacancy(c, w, report.optimum.counts, 1)
        eq = [_label(e.counts) for e in report.equilibria]
        rows += [
            {"c_from": source, "case": "six robots", "slot_optimal": _label(report.optimum.counts),
             "equilibria": ", ".join(eq), "vacancy": "", "learners_modal": learned["base"]},
            {"c_from": source, "case": "high-circuit breakdown", "slot_optimal": _label(high.optimal),
             "equilibria": _label(high.equilibrium), "vacancy": str(high.vacancy), "learners_modal": learned["vacancy"]},
            {"c_from": source, "case": "low-circuit breakdown", "slot_optimal": _label(low.optimal),
             "equilibria": _label(low.equilibrium), "vacancy": str(low.vacancy), "learners_modal": learned["no-vacancy"]},
        ]
        claims += [
            Claim("§5.3", f"model ({source} c) predicts 3:3 for six robots", "3:3",
                  f"slot optimum {_label(report.optimum.counts)}, equilibria {eq}", "equal",
                  verdict(_label(report.optimum.counts) == "3:3" and eq == ["3:3"]), must_hold=required),
            Claim("§5.3", f"model ({source} c): a high-circuit breakdown creates a vacancy, filled to 3:2", "vacancy, 3:2",
                  f"vacancy {high.vacancy}, optimum {_label(high.optimal)}, moves {high.optimal_moves}",
                  "equal", verdict(high.vacancy and _label(high.optimal) == "3:2"), must_hold=required),
            Claim("§5.3", f"model ({source} c): a low-circuit breakdown creates no vacancy", "no vacancy, 3:2",
                  f"vacancy {low.vacancy}, optimum {_label(low.optimal)}", "equal",
                  verdict(not low.vacancy and _label(low.optimal) == "3:2"), must_hold=required),
        ]
    for case, run_name, result, want in (("six robots", "base", base, "3:3"),
                                         ("high-circuit breakdown", "vacancy", vac, "3:2"),
                                         ("low-circuit breakdown", "no-vacancy", novac, "3:2")):
        # "Produced by the algorithm" needs the learning effect: the prediction's share
        # above the frozen twin's (same seeds, learning rate 0).
        effect = result.learning_effect.get("predicted_share", {})
        p = effect.get("p")
        claims.append(Claim(
            "§6.1", f"learners produce the predicted allocation ({case})", want,
            f"modal {learned[run_name]} ({mean_share(result, run_name, learned[run_name]):.1f} %); "
            f"{want}: learning {effect.get('learning_mean', float('nan')):.1f} % vs frozen "
            f"{effect.get('frozen_mean', float('nan')):.1f} %, p = {'nan' if p is None else f'{p:.3g}'}",
            "modal state = prediction, and learning > frozen twin at 90 %",
            verdict(learned[run_name] == want and bool(effect.get("significant")))))
    pbr = pbr_distribution(sources["MVA"], w, 6)
    base_table = base.run_table("base")
    ours = dict(zip(base_table["state"], base_table["mean"], strict=True))
    dist = pd.DataFrame({"state": list(pbr), "perturbed_best_response_pct": list(pbr.values()),
                         "tavc_measured_pct": [float(ours.get(s, 0.0)) for s in pbr]})
    claims.append(Claim("Part 3", f"perturbed best response (ε = {EPSILON}) predicts the base distribution",
                        "-", f"TV = {total_variation(pbr, ours):.1f} points; PBR modal "
                        f"{max(pbr, key=pbr.get)}", "reported, no criterion", "info", must_hold=False))
    return CheckResult(NAME, TITLE, claims, tables={"predictions": pd.DataFrame(rows), "pbr_vs_tavc": dist},
                       notes=quick_note(ctx))


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
