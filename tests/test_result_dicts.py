"""Every result type gives its data as a JSON-able dict (``to_dict``)."""

from __future__ import annotations

import json

import numpy as np

from tavc_sched.games.game import Game
from tavc_sched.games.slots import slot_report
from tavc_sched.games.welfare import welfare_report
from tavc_sched.model import load_problem, model_path
from tavc_sched.scheduling.semantics import evaluate
from tavc_sched.scheduling.solvers import solve
from tavc_sched.simulation.experiments.running import run_experiment
from tavc_sched.simulation.theory.mva import load_network, mva


def _round_trips(d: dict) -> dict:
    return json.loads(json.dumps(d, allow_nan=False))


def test_each_result_type_has_a_json_able_dict():
    problem = load_problem(model_path("teaching/idling.toml"))
    result = solve(problem)
    game = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    c = np.array([[0, 3.0, 4.0], [0, 1.9, 2.0]])
    dicts = {
        "Result": result.to_dict(),
        "Evaluation": evaluate(problem, result.schedule).to_dict(),
        "WelfareReport": welfare_report(game).to_dict(),
        "SlotReport": slot_report(c, [1, 1], 2).to_dict(),
        "MVAResult": mva(load_network(model_path("networks/two_queues.toml")), 3).to_dict(),
        "ExperimentResult": run_experiment("base", trials=2, hours=0.2, jobs=1,
                                           progress=False).to_dict(),
    }
    for name, d in dicts.items():
        assert _round_trips(d) == d, name
    # hand-checked values: idling's optimum is proven; the dilemma's PoA is 8/6
    assert dicts["Result"]["status"] == "optimal" and dicts["Result"]["gap"] == 0.0
    assert dicts["WelfareReport"]["price_of_anarchy"] == 8 / 6
    assert dicts["SlotReport"]["slot_optimal"]["state"] == "1:1"
