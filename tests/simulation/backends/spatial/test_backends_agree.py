"""The two backends agree on the base experiment's modal state (issue 5, Tests).

Six TAVC robots on ``base.toml`` under the queueing model and in the 2-D arena. The two
backends get independent seed streams (spawned from the scenario's seed), so agreement
is not an artefact of common random numbers in the learners.

Cost and robustness: 20 trials of 5 h per backend (the convergence period scaled to
1.25 h, as ``stable_window`` does), about 25 s on two cores. Before this test was
written, four other independent seed sets gave 3:3 as the modal state on both backends
in all eight runs, 4 to 10 points above the next state; with 4 trials of 10 h the
modal state varied from seed set to seed set (3:3, 2:4, 4:2), which is why the test
uses many shorter trials.
"""

from __future__ import annotations

import numpy as np
import pytest

from tavc_sched.model import model_path
from tavc_sched.simulation.batch.runner import run_trials
from tavc_sched.simulation.experiments.running import run_summary, stable_window
from tavc_sched.simulation.scenario import load_scenario

TRIALS, HOURS = 20, 5.0


@pytest.mark.slow
def test_backends_agree_on_the_base_modal_state():
    scenario = load_scenario(model_path("scenarios/base.toml"))
    window = stable_window(scenario, HOURS)
    streams = np.random.SeedSequence(scenario.seed).spawn(2)
    modal = {}
    for backend, stream in zip(("queueing", "spatial"), streams, strict=True):
        logs = run_trials(scenario, trials=TRIALS, seed=stream, backend=backend,
                          hours=HOURS, jobs=2, progress=False)
        modal[backend] = run_summary(logs, window)["modal_state"]
    assert modal["queueing"] == modal["spatial"], modal
