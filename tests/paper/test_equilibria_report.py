"""The report makes §7.2's argument for Tables 1-4 (issue 28, item 5): the pinned
allocations' equilibria beside what the learners do."""

from __future__ import annotations

from pathlib import Path

from paper_checks._experiments import equilibria_table, equilibrium_claims, settled_scenario
from tavc_sched.simulation.analysis.equilibria import scenario_equilibria
from tavc_sched.simulation.experiments.running import run_experiment
from tavc_sched.simulation.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "models" / "scenarios"


def test_a_breakdown_settles_to_five_robots_and_no_events():
    sc = settled_scenario(load_scenario(SCENARIOS / "vacancy.toml"))
    assert len(sc.robots) == 5 and sc.events == ()
    # Without events the scenario is unchanged.
    base = load_scenario(SCENARIOS / "base.toml")
    assert base.events == () and settled_scenario(base).robots == base.robots


def test_the_sentence_says_why_the_predicted_state_is_or_is_not_an_equilibrium():
    result = run_experiment("heterogeneous", trials=2, hours=1.0, jobs=1, progress=False)
    eq = scenario_equilibria(settled_scenario(load_scenario(SCENARIOS / "heterogeneous.toml")),
                             trials=3, hours=4.0)
    rows, line = equilibrium_claims("Table 4", eq, result)
    assert line.startswith("Table 4: §7.2's argument, computed (3 trials x 4 h")
    labels = eq.labels
    equilibria = [labels[i] for i in eq.equilibria]
    if "3:0" in equilibria:
        assert "3:0 is an equilibrium" in line
    else:
        assert "3:0 is not an equilibrium" in line and "moving to" in line
    assert all(r.verdict == "info" and not r.must_hold for r in rows)
    table = equilibria_table(eq)
    assert len(table) == 16 and table["equilibrium"].sum() == len(equilibria)
    assert set(table.loc[table["equilibrium"], "state"]) == set(equilibria)
