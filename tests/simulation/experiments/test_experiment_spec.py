"""Experiments as data: the shipped files, a user's own file, and files that are wrong."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from tavc_sched._errors import ModelError
from tavc_sched.cli import main
from tavc_sched.simulation.experiments.running import run_experiment
from tavc_sched.simulation.experiments.spec import (
    CLAIM_KINDS,
    EXPERIMENTS_DIR,
    experiment_from_mapping,
    experiment_spec,
    load_experiment,
    shipped_experiments,
)

SCENARIOS = EXPERIMENTS_DIR.parent / "scenarios"

#: The paper's claims per experiment, in the order the report lists them, written out
#: from the paper's sections 5.3-6 (the oracle the shipped files are read against).
PAPER_CLAIMS = {
    "base": ["modal state", "3:3 share above random (90 %)",
             "3:3 significantly above every other state",
             "performance above random (90 %)", "random matches the binomial baseline"],
    "vacancy": ["modal state", "3:2 share above random (90 %)",
                "3:2 significantly above every other state",
                "performance above random (90 %)", "random matches the binomial baseline",
                "breakdown removed a robot in every trial of vacancy",
                "breakdown removed a robot in every trial of vacancy-random",
                "breakdown removed a robot in every trial of hand-coded-breakdown",
                "breakdown removed a robot in every trial of vacancy-frozen",
                "performance above hand-coded (90 %)", "performance drops after the breakdown"],
    # Table 4 (section 6.2): the optimal state's relative increase over random (Fig. 9 b)
    # first, then the claims judged by criteria the paper's own figures fail (stricter).
    "heterogeneous": ["3:0 has the largest relative increase over random",
                      "3:0 significantly above every other state",
                      "performance above random (90 %)", "random matches the binomial baseline",
                      "3:0 share above random (90 %)",
                      "fast robots value the high-value task more than slow robots"],
}


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def _study(tmp_path: Path, claims: str = "", **head: str) -> Path:
    """A breakdown study of a user's own: base, then a low-circuit breakdown, with the
    shipped scenarios named by absolute path (the file lives outside models/)."""
    head = {"trials": "2", "predicted": '"3:2"', **head}
    extra = "".join(f"{k} = {v}\n" for k, v in head.items())
    return _write(tmp_path / "my_study.toml", f"""
[experiment]
name = "my-study"
title = "My breakdown study"
main = "after"
control = "after-random"
{extra}
[[runs]]
name = "before"
scenario = "{SCENARIOS / 'base.toml'}"
role = "tavc"

[[runs]]
name = "after"
scenario = "{SCENARIOS / 'no_vacancy.toml'}"
role = "tavc"
depends_on = "before"

[[runs]]
name = "before-random"
scenario = "{SCENARIOS / 'base_random.toml'}"
role = "random"

[[runs]]
name = "after-random"
scenario = "{SCENARIOS / 'no_vacancy_random.toml'}"
role = "random"
depends_on = "before-random"

[[lines]]
label = "TAVC"
runs = ["before", "after"]

{claims or '''
[[claims]]
kind = "modal"

[[claims]]
kind = "breakdown_removed"

[[claims]]
kind = "performance_not_different"
against = "before"
'''}
""")


def test_the_shipped_files_state_the_papers_claims():
    runs = {name: run_experiment(name, trials=2, hours=0.2, jobs=1, progress=False)
            for name in PAPER_CLAIMS}
    for name, claims in PAPER_CLAIMS.items():
        assert runs[name].checks["claim"].tolist() == claims, name


def test_the_shipped_files_are_the_catalogue():
    specs = shipped_experiments()
    assert list(specs) == ["base", "vacancy", "no-vacancy", "hand-coded", "heterogeneous"]
    # no-vacancy continues base, compares with vacancy, and records base -> vacancy ->
    # no-vacancy in a sweep, in the order its file defines the runs.
    nv = specs["no-vacancy"]
    assert nv.run("no-vacancy").depends_on == "base" and "vacancy" in nv.runs
    assert nv.learning_chain == ("base", "vacancy", "no-vacancy")
    assert specs["hand-coded"].learning_chain == ()
    assert specs["heterogeneous"].measured_convergence
    assert {c.kind for s in specs.values() for c in s.claims} == set(CLAIM_KINDS)


def test_a_users_file_runs_from_the_command_line(tmp_path, capsys):
    path = _study(tmp_path)
    assert main(["validate", str(path)]) == 0
    assert "valid experiment" in capsys.readouterr().out
    status = main(["experiment", str(path), "--trials", "2", "--hours", "0.2", "--json",
                   "--out", str(tmp_path / "out")])
    out = json.loads(capsys.readouterr().out)
    assert status == 0 and out["experiment"] == "my-study" and out["main"] == "after"
    # The frozen twins are added without being listed, each chain continuing its own.
    assert set(out["runs"]) == {"before", "after", "before-random", "after-random",
                                "before-frozen", "after-frozen"}
    assert [c["claim"] for c in out["checks"]] == [
        "modal state",
        "breakdown removed a robot in every trial of after",
        "breakdown removed a robot in every trial of after-random",
        "breakdown removed a robot in every trial of after-frozen",
        "performance not different from before"]
    assert out["learning_effect"]["predicted_share"]["state"] == "3:2"
    assert (tmp_path / "out" / "my-study" / "checks.csv").is_file()


def test_a_claims_threshold_is_read_from_the_file(tmp_path):
    # The same trials judged against two thresholds: the TV distance is the same number,
    # and only the verdict moves with tv_below.
    verdicts = {}
    for tv in ("0.001", "100.0"):
        path = _study(tmp_path, f"[[claims]]\nkind = 'control_matches_baseline'\ntv_below = {tv}\n")
        r = run_experiment(load_experiment(path), trials=2, hours=0.2, jobs=1, progress=False)
        row = r.checks.iloc[0]
        verdicts[tv] = (row["observed"], bool(row["holds"]), row["expected"])
    assert verdicts["0.001"][0] == verdicts["100.0"][0]
    assert (verdicts["0.001"][1], verdicts["100.0"][1]) == (False, True)
    assert verdicts["100.0"][2] == "total-variation distance < 100 points"


@pytest.mark.parametrize(("claims", "head", "key", "message"), [
    ("[[claims]]\nkind = 'mode'\n", {}, "claims[0].kind", "unknown claim kind 'mode'"),
    ("[[claims]]\nkind = 'performance_above'\n", {}, "claims[0].against",
     "a performance_above claim needs against"),
    ("[[claims]]\nkind = 'performance_above'\nagainst = 'nowhere'\n", {},
     "claims[0].performance_above", "unknown run 'nowhere'"),
    ("[[claims]]\nkind = 'group_gap'\ngroups = ['fast']\n", {}, "claims[0].groups",
     "two different group names"),
    ("[[claims]]\nkind = 'modal'\nalpha = 0.05\n", {}, "claims[0].alpha", "unknown key"),
    ("[[claims]]\nkind = 'modal'\n", {"trials": "1"}, "experiment.trials",
     "an integer >= 2"),
    ("[[claims]]\nkind = 'modal'\n", {"census_hours": "[-1.0]"},
     "experiment.census_hours[0]", "> 0"),
])
def test_a_wrong_file_names_the_file_and_the_key(tmp_path, claims, head, key, message):
    path = _study(tmp_path, claims, **head)
    with pytest.raises(ModelError, match=message) as err:
        load_experiment(path)
    assert err.value.file == str(path) and err.value.key == key


def test_a_wrong_run_table_names_the_key(tmp_path):
    path = _study(tmp_path)
    text = path.read_text(encoding="utf-8")
    cases = {
        "runs.after.depends_on": text.replace('depends_on = "before"\n', 'depends_on = "later"\n', 1),
        "runs[0].name": text.replace('name = "before"\n', 'name = "before-frozen"\n', 1),
        "runs[0].role": text.replace('role = "tavc"', 'role = "frozen"', 1),
        "lines.TAVC": text.replace('runs = ["before", "after"]', 'runs = ["before", "later"]'),
        "claim": text + "\n[[claim]]\nkind = 'modal'\n",
    }
    for key, bad in cases.items():
        _write(path, bad)
        with pytest.raises(ModelError) as err:
            load_experiment(path)
        assert err.value.key == key, (key, str(err.value))
    # A cycle: before continues after, which continues before.
    _write(path, text.replace('role = "tavc"\n', 'role = "tavc"\ndepends_on = "after"\n', 1))
    with pytest.raises(ModelError, match="cycle"):
        load_experiment(path)


def test_a_missing_scenario_and_an_unknown_name_are_refused(tmp_path, capsys):
    path = _study(tmp_path)
    _write(path, path.read_text(encoding="utf-8").replace("no_vacancy.toml", "nowhere.toml"))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "runs.after.scenario" in err and "nowhere.toml" in err
    with pytest.raises(ModelError, match="unknown experiment 'nonesuch'"):
        experiment_spec("nonesuch")
    assert main(["experiment", "nonesuch"]) == 2
    assert "or an experiment file" in capsys.readouterr().err


def test_the_documented_example_is_a_valid_file():
    # docs/experiments.md, "An experiment of your own": the file a reader copies.
    doc = (Path(__file__).resolve().parents[3] / "docs" / "experiments.md").read_text("utf-8")
    section = doc.split("## An experiment of your own", 1)[1]
    block = section.split("```toml\n", 1)[1].split("```", 1)[0]
    spec = experiment_from_mapping(tomllib.loads(block), folder=EXPERIMENTS_DIR)
    assert spec.name == "my-study" and spec.run("after").depends_on == "before"
    assert all(spec.scenario_path(r).is_file() for r in spec.own_runs)
    assert [c.kind for c in spec.claims] == ["modal", "performance_not_different"]
