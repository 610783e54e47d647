"""The games commands on every shipped paper and teaching model, through the CLI.

The issue this guards: ``tavc nash models/paper/table5.toml`` (the default reward payoff)
exited 3 because the mixed-equilibrium report was handed floats where it expected exact
fractions. The tests went through the API with cost payoffs only, so every combination
below is run through ``tavc_sched.cli.main`` and must end in exit 0, or in exit 2 with one
line naming the file, never in an internal error.
"""

from __future__ import annotations

import json

import pytest

from tavc_sched.cli import main
from tavc_sched.model import model_path

PAPER = ["paper/table5.toml", "paper/table6.toml", "paper/eq14.toml"]
TEACHING = ["teaching/circuits_cn.toml", "teaching/classical_r.toml", "teaching/idling.toml",
            "teaching/interference.toml", "teaching/p2_wspt.toml", "teaching/synergy.toml"]
MODELS = PAPER + TEACHING
COUNT_BASED = ["teaching/circuits_cn.toml", "teaching/interference.toml", "teaching/synergy.toml"]

# A problem whose idle strategy has no processing time cannot be read as a cost game;
# files that declare allow_idle are refused with --payoff cost (exit 2, by design).
IDLE_FILES = {"teaching/idling.toml"}
# Table files without idle entries cannot offer --idle.
NO_IDLE_ENTRIES = set(PAPER)


def _run(capsys, argv: list[str]) -> tuple[int, str, str]:
    rc = main(argv)
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def _refused_cleanly(rc: int, err: str, path: str) -> None:
    lines = err.strip().splitlines()
    assert rc == 2, err
    assert len(lines) == 1 and path in lines[0], lines
    assert "internal error" not in err and "Traceback" not in err


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("payoff", ["reward", "cost"])
@pytest.mark.parametrize("extra", [[], ["--gambit"], ["--epsilon", "0.5"], ["--json"], ["--idle"]],
                         ids=["plain", "gambit", "epsilon", "json", "idle"])
def test_nash_every_model_and_option(capsys, name, payoff, extra):
    path = str(model_path(name))
    rc, out, err = _run(capsys, ["nash", path, "--payoff", payoff, *extra])
    if payoff == "cost" and (name in IDLE_FILES or "--idle" in extra):
        # --idle with cost is a usage error about the flag; an idle file names itself.
        assert rc == 2 and len(err.strip().splitlines()) == 1, err
        return
    if "--idle" in extra and name in NO_IDLE_ENTRIES:
        _refused_cleanly(rc, err, path)
        return
    assert rc == 0, err
    if "--json" in extra:
        d = json.loads(out)
        assert {"pure_equilibria", "mixed_equilibria", "price_of_anarchy"} <= set(d)
    else:
        assert "pure equilibri" in out or "no pure equilibrium" in out


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("payoff", ["reward", "cost"])
@pytest.mark.parametrize("kind", ["better", "best"])
def test_response_graph_every_model(capsys, tmp_path, name, payoff, kind):
    path = str(model_path(name))
    out_file = tmp_path / "g.png"
    rc, out, err = _run(capsys, ["response-graph", path, "--payoff", payoff, "--kind", kind,
                                 "--out", str(out_file)])
    if payoff == "cost" and name in IDLE_FILES:
        _refused_cleanly(rc, err, path)
        return
    assert rc == 0, err
    assert out_file.stat().st_size > 0


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("extra", [[], ["--idle"], ["--json"], ["--remove", "first"], ["--remove", "last"]],
                         ids=["plain", "idle", "json", "remove-first", "remove-last"])
def test_slots_every_model(capsys, name, extra):
    from tavc_sched.model import load_problem

    path = str(model_path(name))
    p = load_problem(path)
    if extra and extra[0] == "--remove":
        extra = ["--remove", p.classes[0 if extra[1] == "first" else -1].name]
    rc, out, err = _run(capsys, ["slots", path, "--robots", "2", *extra])
    if name not in COUNT_BASED:
        _refused_cleanly(rc, err, path)
        assert "count-based" in err
        return
    if rc == 2:
        # Only --remove of a class the slot optimum leaves empty may be refused, by name.
        assert extra[:1] == ["--remove"] and "--remove" in err and extra[1] in err, err
        assert len(err.strip().splitlines()) == 1
        return
    assert rc == 0, err
    assert "slot" in out


def _target(name: str) -> str:
    from tavc_sched.model import load_problem

    p = load_problem(model_path(name))
    return ",".join([p.classes[0].name] * p.m)


@pytest.mark.parametrize("name", MODELS)
def test_design_rewards_every_model(capsys, name):
    path = str(model_path(name))
    rc, out, err = _run(capsys, ["design-rewards", path, "--target", _target(name), "--json"])
    assert rc == 0, err
    assert "largest_margin" in json.loads(out)


# ---------------------------------------------------------------- hand-derived results
def _nash(capsys, name, *extra):
    path = name if name.startswith("/") else str(model_path(name))
    rc, out, err = _run(capsys, ["nash", path, *extra, "--json"])
    assert rc == 0, err
    return json.loads(out)


def test_table5_default_reward_payoff_is_the_dilemma(capsys):
    # Table 5 times (m1/m2): [k1,k1] 3/3, [k1,k2] 5/2, [k2,k1] 2/5, [k2,k2] 4/4; w = 1, so
    # rewards 1/g: [k1,k1] 1/3 each, [k1,k2] 1/5 and 1/2, [k2,k2] 1/4 each.
    # m1 against k1: k2 pays 1/2 > 1/3; against k2: k2 pays 1/4 > 1/5 -> k2 dominant
    # (and m2 by symmetry): the only equilibrium is [k2, k2], welfare 1/4 + 1/4 = 0.5.
    # Best total: [k1,k2] = 1/5 + 1/2 = 0.7 > [k1,k1] = 2/3, so PoA = PoS = 0.7/0.5 = 1.4.
    d = _nash(capsys, "paper/table5.toml")
    assert [e["profile"] for e in d["pure_equilibria"]] == [["k2", "k2"]]
    assert d["pure_equilibria"][0]["payoffs"] == [0.25, 0.25]
    assert d["pure_equilibria"][0]["welfare"] == pytest.approx(0.5)
    assert d["social_optimum"]["welfare"] == pytest.approx(0.7)
    assert [p["profile"] for p in d["social_optimum"]["profiles"]] == [["k1", "k2"], ["k2", "k1"]]
    assert d["price_of_anarchy"] == pytest.approx(1.4) and d["price_of_stability"] == pytest.approx(1.4)
    # The only mixed equilibrium is the pure one (strict dominance), as exact fractions.
    assert [e["strategies"] for e in d["mixed_equilibria"]] == [[{"k1": "0", "k2": "1"}] * 2]
    assert "prisoners_dilemma" in d["classification"]["labels"]


def test_table5_human_output_names_the_equilibrium(capsys):
    rc, out, err = _run(capsys, ["nash", str(model_path("paper/table5.toml"))])
    assert rc == 0, err
    assert "[k2, k2]  state 0:2  payoffs [0.25, 0.25]  total 0.5" in out
    assert "price of anarchy 1.4" in out


def test_table5_cost_payoff(capsys):
    # Costs: m1 against k1: k2 takes 2 < 3; against k2: 4 < 5 -> k2 dominant; [k2,k2]
    # costs 8 in total, the optimum [k1,k1] 6: PoA = 8/6 = 4/3.
    d = _nash(capsys, "paper/table5.toml", "--payoff", "cost")
    assert [e["profile"] for e in d["pure_equilibria"]] == [["k2", "k2"]]
    assert d["social_optimum"]["welfare"] == 6 and d["price_of_anarchy"] == pytest.approx(4 / 3)


@pytest.mark.parametrize("payoff, payoffs", [("cost", [3.0, 1.5]), ("reward", [0.375, 0.75])])
def test_table6_mixed_equilibrium_by_hand(capsys, payoff, payoffs):
    # Table 6 times: m1 [k1,k1] 2, [k1,k2] 4, [k2,k1] 4, [k2,k2] 2 (m1 wants to match);
    # m2 2, 1, 1, 2 (m2 wants to differ): matching pennies, no pure equilibrium.
    # m2 plays k1 w.p. q making m1 indifferent: 2q + 4(1-q) = 4q + 2(1-q) -> q = 1/2;
    # m1 plays k1 w.p. p making m2 indifferent: 2p + (1-p) = p + 2(1-p) -> p = 1/2.
    # Expected costs: m1 (2+4)/2 = 3, m2 (2+1)/2 = 1.5; rewards 1/g: m1 (1/2+1/4)/2 = 0.375,
    # m2 (1/2+1)/2 = 0.75. The reward game has the same best replies, so the same mix.
    d = _nash(capsys, "paper/table6.toml", "--payoff", payoff)
    assert d["pure_equilibria"] == [] and d["price_of_anarchy"] is None
    assert len(d["mixed_equilibria"]) == 1
    e = d["mixed_equilibria"][0]
    assert e["strategies"] == [{"k1": "1/2", "k2": "1/2"}, {"k1": "1/2", "k2": "1/2"}]
    assert e["payoffs"] == pytest.approx(payoffs)
    assert d["cycles"] and "closed_cycle" in d["classification"]["labels"]


def test_eq14_as_printed_has_no_dilemma(capsys):
    # Eq. 14 as printed: [k1,k2] -> 2/5, [k2,k1] -> 5/2 (DESIGN.md errata). Rewards: m1
    # against k1: k1 1/3 > k2 1/5; against k2: k1 1/2 > k2 1/4 -> [k1,k1] (welfare 2/3)
    # is the unique equilibrium; the optimum [k1,k2] = 1/2 + 1/5 = 0.7: PoA = 0.7/(2/3) = 1.05.
    d = _nash(capsys, "paper/eq14.toml")
    assert [e["profile"] for e in d["pure_equilibria"]] == [["k1", "k1"]]
    assert d["price_of_anarchy"] == pytest.approx(1.05)
    assert "prisoners_dilemma" not in d["classification"]["labels"]


def test_negative_class_value_is_analysed(capsys, tmp_path):
    # validate accepts negative values; with w = -1 the rewards are -1/g: m1 against k1:
    # k1 -1/3 > k2 -1/2; against k2: k1 -1/5 > k2 -1/4 -> [k1, k1] is the equilibrium.
    src = model_path("paper/table5.toml").read_text()
    f = tmp_path / "neg.toml"
    f.write_text(src.replace("value = 1.0", "value = -1.0"))
    d = _nash(capsys, str(f))
    assert [e["profile"] for e in d["pure_equilibria"]] == [["k1", "k1"]]
    assert d["price_of_anarchy"] is None  # welfare of mixed sign has no ratio (welfare.py)
