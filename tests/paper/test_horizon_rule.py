"""The paper-horizon rule (``paper_checks.horizon``): replication on K calibration sets."""

from __future__ import annotations

import pandas as pd
import pytest

from paper_checks import horizon
from tavc_sched.simulation.experiments import replication


def _rows(experiment: str, claim: str, h: float, held: int, k: int = 10,
          effect: bool | None = True) -> list[dict]:
    """``held`` of ``k`` seed sets on which the claim holds at horizon ``h``."""
    return [{"experiment": experiment, "claim": claim, "horizon_h": h, "seed_set": i,
             "holds": i < held, "learning_effect": effect, "p": 0.01, "effect_p": 0.01}
            for i in range(k)]


def _table(outcomes: dict[tuple[str, str], dict[float, int]], **kw) -> pd.DataFrame:
    rows = [r for (exp, claim), per in outcomes.items() for h, held in per.items()
            for r in _rows(exp, claim, h, held, **kw)]
    return pd.DataFrame(rows)


def test_shortest_horizon_from_which_every_claim_reaches_90_percent():
    table = _table({("base", "modal state"): {10.0: 3, 20.0: 9, 50.0: 10, 100.0: 10},
                    ("vacancy", "modal state"): {10.0: 2, 20.0: 10, 50.0: 9, 100.0: 10}})
    h, per = horizon.horizon_from_replication(table)
    assert h == 20.0                              # 9 of 10 is 90 %: enough
    assert per["all_replicate"].tolist() == [False, True, True, True]
    assert per["min_probability"].tolist() == [0.2, 0.9, 0.9, 1.0]


def test_eight_of_ten_is_not_enough():
    table = _table({("base", "a"): {10.0: 8, 20.0: 10}, ("base", "b"): {10.0: 10, 20.0: 10}})
    assert horizon.horizon_from_replication(table)[0] == 20.0


def test_a_dip_at_a_longer_candidate_moves_h_past_it():
    # Replicates at 20 h, not at 50 h, again at 100 h and 200 h: H is 100 h.
    table = _table({("base", "a"): {10.0: 0, 20.0: 10, 50.0: 7, 100.0: 10, 200.0: 9}})
    h, per = horizon.horizon_from_replication(table)
    assert h == 100.0 and per["replicated"].tolist() == [0, 1, 0, 1, 1]


def test_no_horizon_when_the_longest_candidate_fails():
    table = _table({("base", "a"): {50.0: 10, 100.0: 10}, ("vacancy", "b"): {50.0: 10, 100.0: 8}})
    assert horizon.horizon_from_replication(table)[0] is None


def test_only_learner_claims_choose():
    # A claim without a learning effect, and 'performance above hand-coded', fail
    # everywhere; they do not hold the choice back.
    table = pd.concat([
        _table({("base", "modal state"): {10.0: 4, 50.0: 10}}),
        _table({("base", "random matches the binomial baseline"): {10.0: 0, 50.0: 0}},
               effect=None),
        _table({("vacancy", "performance above hand-coded (90 %)"): {10.0: 0, 50.0: 0}}),
    ], ignore_index=True)
    h, per = horizon.horizon_from_replication(table)
    assert h == 50.0 and per["learner_claims"].tolist() == [1, 1]


def test_the_threshold_is_a_parameter():
    table = _table({("base", "a"): {10.0: 7, 20.0: 10}})
    assert horizon.horizon_from_replication(table, threshold=0.7)[0] == 10.0
    assert horizon.horizon_from_replication(table)[0] == 20.0


def test_calibration_and_validation_sets_are_disjoint_and_not_the_scenarios():
    cal, val = horizon.calibration_seeds(), horizon.validation_seeds()
    assert len(cal) >= 10 and len(val) >= 5
    assert cal[0] == horizon.CALIBRATION_SEED           # the old single set is set 0
    assert not set(cal) & set(val) and None not in val
    assert not set(val) & set(horizon.calibration_seeds(10_000))


def test_choose_runs_the_calibration_sets_and_applies_the_rule(monkeypatch):
    seen = []

    def fake(names, *, seed_sets, horizons, **_):
        seen.append((tuple(names), list(seed_sets), tuple(horizons)))
        held = {10.0: 5, 20.0: 10, 25.0: 4, 30.0: 9, 50.0: 10}
        table = _table({(n, "modal state"): {h: held.get(h, 10) for h in horizons}
                        for n in names}, k=len(seed_sets))
        return replication.ReplicationResult(tuple(names), tuple(horizons), "paper", {}, "q",
                                             None, list(seed_sets), table,
                                             replication.summarise(table))

    monkeypatch.setattr(replication, "replicate", fake)
    choice = horizon.choose(sets=10, softmax_candidates=(25.0, 50.0), progress=False)
    assert seen[0] == (horizon.EPSILON_EXPERIMENTS, horizon.calibration_seeds(10),
                       horizon.CANDIDATES_H)
    assert seen[1][0] == ("heterogeneous",)
    assert choice["epsilon"] == 20.0 and choice["softmax"] == 50.0
    assert set(choice["calibration"]["k"]) == {10}
    assert {"ci_low", "ci_high", "probability", "rule"} <= set(choice["calibration"].columns)


def test_write_records_the_rule_and_the_calibration(tmp_path, monkeypatch):
    import tomllib

    from tavc_sched.simulation.experiments.running import load_parameter_set

    table = _table({("base", "modal state"): {10.0: 4, 50.0: 10}})
    monkeypatch.setattr(replication, "replicate", lambda names, **kw: replication.ReplicationResult(
        tuple(names), (10.0, 50.0), "paper", {}, "q", None, list(kw["seed_sets"]), table,
        replication.summarise(table)))
    choice = horizon.choose(sets=10, softmax=False, progress=False)
    path = horizon.write(choice, tmp_path / "paper-horizon.toml")
    data = tomllib.loads(path.read_text())
    assert data["horizon"] == {"epsilon": 50.0}
    assert "90 %" in data["parameters"]["rule"] and "K = 10" in data["parameters"]["rule"]
    assert data["parameters"]["calibration"][0]["k"] == 10
    load_parameter_set(path)                          # a valid parameter-set file
    # --validate --write keeps the validation schema the report reads.
    val = pd.DataFrame([{"seed_set": s, "experiment": "base", "claim": "modal state",
                         "holds": s % 2 == 0, "p": 0.01, "effect_p": 0.02}
                        for s in horizon.validation_seeds()])
    horizon.write_validation(val, path)
    rows = tomllib.loads(path.read_text())["parameters"]["validation"]
    assert len(rows) == 5 and {"experiment", "claim", "seed_set", "holds", "p"} <= set(rows[0])
    summary = horizon.validation_summary(val)
    assert summary[["held", "k"]].values.tolist() == [[3, 5]]


def test_the_procedure_runs_at_a_tiny_size(tmp_path, capsys):
    # The command end to end on the real simulator: 2 sets x 2 trials, one short horizon
    # is no calibration, so --write is refused below 10 sets; the run itself works.
    argv = ["--sets", "2", "--trials", "2", "--jobs", "1", "--out", str(tmp_path)]
    monkey_candidates = pytest.MonkeyPatch()
    monkey_candidates.setattr(horizon, "CANDIDATES_H", (0.3, 0.6))
    monkey_candidates.setattr(horizon, "CANDIDATES_SOFTMAX_H", (0.3,))
    try:
        assert horizon.main(argv) == 0
    finally:
        monkey_candidates.undo()
    out = capsys.readouterr().out
    assert "H (Tables 1-3, epsilon-greedy)" in out
    with pytest.raises(SystemExit):
        horizon.main(["--sets", "2", "--write", str(tmp_path / "x.toml")])
