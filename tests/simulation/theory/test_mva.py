"""Tests of Mean Value Analysis against hand derivations and an exact CTMC oracle.

The independent oracle is the continuous-time Markov chain of the network (state =
customers of each class at each station), built from routing matrices and per-visit
service times, and solved with scipy. It knows nothing of MVA: it shares no code with
``tavc_sched.simulation.theory.mva`` beyond the test's own network description.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from ctmc_oracle import ctmc_oracle

from tavc_sched._errors import ModelError, SolverError, TooLargeError
from tavc_sched.simulation.theory.mva import (
    ClosedNetwork,
    Station,
    load_network,
    mva,
    mva_sweep,
    network_from_mapping,
)

NETWORKS = Path(__file__).resolve().parents[3] / "models" / "networks"


# ---------------------------------------------------------------------------------------
# CTMC oracle: ctmc_oracle.py
# ---------------------------------------------------------------------------------------
def visit_ratios(routing: np.ndarray) -> np.ndarray:
    """Solve v = v P with v[0] = 1 (independent of the MVA module)."""
    m = routing.shape[0]
    a = (np.eye(m) - routing).T
    a[0] = 0.0
    a[0, 0] = 1.0
    b = np.zeros(m)
    b[0] = 1.0
    return np.linalg.solve(a, b)


# A 4-station network with probabilistic routing: terminals (delay) -> cpu (fcfs) ->
# disk1 (fcfs, p=0.6) or disk2 (2-server ld, p=0.3) back to cpu, or back to the
# terminals (p=0.1).
ROUTE = np.array([
    [0.0, 1.0, 0.0, 0.0],
    [0.1, 0.0, 0.6, 0.3],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
])
KINDS = ["delay", "fcfs", "fcfs", "ld"]
TWO_SERVERS = [1.0, 2.0]


def _terminal_network(service_per_class, classes=None):
    """The ROUTE network for MVA; service_per_class[i] per-visit times per class."""
    v = visit_ratios(ROUTE)
    stations = []
    for i, kind in enumerate(KINDS):
        stations.append(Station(f"s{i}", kind, service_time=service_per_class[i],
                                visits=[v[i]] * len(np.atleast_1d(service_per_class[i])),
                                rate_multiplier=TWO_SERVERS if kind == "ld" else None))
    return ClosedNetwork(stations, classes=classes), v


def test_single_class_matches_ctmc_with_routing_and_ld_station():
    service = [[5.0], [0.1], [0.3], [0.6]]
    net, v = _terminal_network(service)
    thr, queue, busy = ctmc_oracle(KINDS, service, [ROUTE], [4],
                                   alphas={3: lambda n: min(n, 2)})
    res = mva(net, 4, method="exact")
    # The oracle's throughput is at station 0 (the terminals); one cycle = one visit.
    np.testing.assert_allclose(res.throughput, thr / v[0], rtol=1e-9)
    np.testing.assert_allclose(res.queue_length, queue, rtol=1e-9, atol=1e-12)
    # fcfs utilisation law, and the ld station's busy probability 1 - p(0)
    np.testing.assert_allclose(res.utilisation[1:3, 0], busy[1:3], rtol=1e-9)
    np.testing.assert_allclose(res.utilisation[3, 0], busy[3], rtol=1e-9)
    np.testing.assert_allclose(res.marginals["s3"][0], 1 - busy[3], rtol=1e-9)


def test_multi_class_matches_ctmc_processor_sharing():
    # Class-dependent per-visit times: exact for PS stations (BCMP), which the oracle
    # models; the ld station is a 2-server PS station.
    service = [[5.0, 2.0], [0.1, 0.25], [0.3, 0.2], [0.6, 0.9]]
    net, _ = _terminal_network(service, classes=["a", "b"])
    thr, queue, _ = ctmc_oracle(KINDS, service, [ROUTE, ROUTE], [2, 2],
                                alphas={3: lambda n: min(n, 2)})
    res = mva(net, [2, 2], method="exact")
    np.testing.assert_allclose(res.throughput, thr, rtol=1e-9)
    np.testing.assert_allclose(res.queue_length, queue, rtol=1e-9, atol=1e-12)


def test_two_queue_network_by_hand():
    # D1 = 1, D2 = 2, no think time. MVA by hand:
    # N=1: R=(1,2), X=1/3, Q=(1/3,2/3)
    # N=2: R=(4/3,10/3), X=2/(14/3)=3/7, Q=(4/7,10/7)
    # N=3: R=(11/7,34/7), X=3/(45/7)=7/15, Q=(11/15,34/15)
    # Cross-check N=3 by product form: p(n1,n2) ~ 1^n1 2^n2 over (3,0),(2,1),(1,2),(0,3)
    # = 1,2,4,8 (sum 15); U2 = 14/15 so X = U2/D2 = 7/15.
    net = load_network(NETWORKS / "two_queues.toml")
    for method in ("exact", "load-dependent"):
        res = mva_sweep(net, 3, method=method)
        np.testing.assert_allclose([r.throughput[0] for r in res], [1 / 3, 3 / 7, 7 / 15])
        np.testing.assert_allclose(res[-1].queue_length[:, 0], [11 / 15, 34 / 15])
        np.testing.assert_allclose(res[-1].response_time[:, 0], [11 / 7, 34 / 7])


def test_multi_class_single_station_by_hand():
    # One PS server, class a needs 1 s, class b 2 s, one customer of each, no think:
    # K=(1,0): Q=1; K=(0,1): Q=1. K=(1,1): R_a = 1*(1+1) = 2, X_a = 1/2;
    # R_b = 2*(1+1) = 4, X_b = 1/4. (Both always share the server, so a completes at
    # rate 1/2 and b at rate 1/4: agrees.)
    net = ClosedNetwork([Station("cpu", demand=[1.0, 2.0])], classes=["a", "b"])
    res = mva(net, [1, 1])
    np.testing.assert_allclose(res.throughput, [0.5, 0.25])
    np.testing.assert_allclose(res.cycle_time, [2.0, 4.0])


@pytest.mark.parametrize("population", [[3], [2, 3], [1, 2, 2]])
def test_random_networks_with_think_time_match_ctmc(population):
    # Random class-dependent demands, a load-dependent station with a non-integer
    # alpha and per-class think times. In the oracle the network is a cycle
    # d -> q1 -> q2 -> m -> think -> d (one visit each, so service time = demand) and
    # the think time is a fifth, delay, station.
    rng = np.random.default_rng(4)
    c = len(population)
    demand = {"d": rng.uniform(1, 3, c), "q1": rng.uniform(0.5, 2, c),
              "q2": rng.uniform(0.5, 2, c), "m": rng.uniform(0.5, 2, c)}
    think = rng.uniform(0, 2, c)
    alpha = [1, 1.8, 2.5]
    net = ClosedNetwork(
        [Station("d", "delay", demand=demand["d"]),
         Station("q1", "fcfs", demand=demand["q1"]),
         Station("q2", "fcfs", demand=demand["q2"]),
         Station("m", "ld", demand=demand["m"], rate_multiplier=alpha)],
        think_time=think)
    service = [*demand.values(), think]
    cycle = np.roll(np.eye(5), 1, axis=1)
    thr, queue, busy = ctmc_oracle(["delay", "fcfs", "fcfs", "ld", "delay"], service,
                                   [cycle] * c, population,
                                   alphas={3: lambda n: alpha[min(n, len(alpha)) - 1]})
    res = mva(net, population, method="exact")
    np.testing.assert_allclose(res.throughput, thr, rtol=1e-9)
    np.testing.assert_allclose(res.queue_length, queue[:4], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res.throughput * net.think, queue[4], rtol=1e-9)
    np.testing.assert_allclose(res.utilisation[1:4].sum(axis=1), busy[1:4], rtol=1e-9)
    np.testing.assert_allclose(res.cycle_time, np.array(population) / thr, rtol=1e-9)


def test_exact_equals_load_dependent_without_ld_stations():
    net = load_network(NETWORKS / "two_class_batch.toml")
    a = mva(net, [3, 2], method="exact")
    b = mva(net, [3, 2], method="load-dependent")
    np.testing.assert_allclose(a.throughput, b.throughput, rtol=1e-10)
    np.testing.assert_allclose(a.queue_length, b.queue_length, rtol=1e-10)
    np.testing.assert_allclose(a.utilisation, b.utilisation, rtol=1e-10)


def test_ld_with_alpha_n_is_a_delay_station():
    n = 6
    ld = ClosedNetwork([Station("q", demand=1.0),
                        Station("z", "ld", demand=3.0, rate_multiplier=np.arange(1, n + 1))])
    delay = ClosedNetwork([Station("q", demand=1.0), Station("z", "delay", demand=3.0)])
    np.testing.assert_allclose(mva(ld, n).throughput, mva(delay, n).throughput, rtol=1e-12)


def test_identical_classes_reduce_to_single_class():
    single = ClosedNetwork([Station("a", demand=1.0), Station("b", demand=0.5),
                            Station("z", "delay", demand=2.0)])
    multi = ClosedNetwork([Station("a", demand=[1.0, 1.0]), Station("b", demand=[0.5, 0.5]),
                           Station("z", "delay", demand=[2.0, 2.0])], classes=["x", "y"])
    s = mva(single, 5)
    m = mva(multi, [2, 3])
    np.testing.assert_allclose(m.throughput.sum(), s.throughput[0], rtol=1e-12)
    np.testing.assert_allclose(m.throughput, s.throughput[0] * np.array([2, 3]) / 5)
    np.testing.assert_allclose(m.queue_length.sum(axis=1), s.queue_length[:, 0], rtol=1e-12)


def test_schweitzer_close_to_exact_for_large_population():
    # Bard-Schweitzer's error is known to be a few percent at worst and to vanish as
    # N grows (and at N = 1 it is exact only for one class); check 1 % at N = 100.
    net = load_network(NETWORKS / "interactive.toml")
    exact = mva(net, 100, method="exact")
    approx = mva(net, 100, method="schweitzer")
    assert approx.iterations is not None and approx.iterations > 1
    np.testing.assert_allclose(approx.throughput, exact.throughput, rtol=0.01)
    multi = load_network(NETWORKS / "two_class_batch.toml")
    e2 = mva(multi, [20, 20], method="exact")
    a2 = mva(multi, [20, 20], method="schweitzer")
    np.testing.assert_allclose(a2.throughput, e2.throughput, rtol=0.03)


def test_schweitzer_reports_non_convergence_and_refuses_ld():
    net = load_network(NETWORKS / "interactive.toml")
    with pytest.raises(SolverError, match="did not converge in 2 iterations"):
        mva(net, 50, method="schweitzer", max_iter=2)
    ld = load_network(NETWORKS / "multiserver.toml")
    with pytest.raises(ModelError, match="ld"):
        mva(ld, 5, method="schweitzer")


def test_large_lattice_is_refused_before_any_work(monkeypatch):
    from tavc_sched.simulation.theory import mva as mva_module

    net = ClosedNetwork([Station("a", demand=[1.0] * 4)], classes=list("abcd"))

    def never(*args, **kwargs):
        raise AssertionError("the exact recursion started")

    # The refusal comes from the size estimate: the recursion is never entered (a
    # check on the work done, not on the clock).
    monkeypatch.setattr(mva_module, "_exact", never)
    with pytest.raises(TooLargeError, match="1,874,161 population vectors"):   # 37^4
        mva(net, [36] * 4, method="exact")
    monkeypatch.undo()
    # auto falls back to Schweitzer for such a network
    assert mva(net, [36] * 4).method == "schweitzer"


def test_sweep_matches_single_solutions_and_frames():
    net = load_network(NETWORKS / "multiserver.toml")
    sweep = mva_sweep(net, 5)
    for n, res in enumerate(sweep, start=1):
        np.testing.assert_allclose(res.throughput, mva(net, n).throughput, rtol=1e-12)
    frame = sweep[-1].to_frame()
    assert set(frame.columns) >= {"station", "class", "throughput", "response_time",
                                  "queue_length", "utilisation"}
    assert len(frame) == net.n_stations
    out = sweep[-1].to_dict()
    assert set(out["stations"]) == {s.name for s in net.stations}


def test_every_shipped_network_loads_and_solves():
    files = sorted(NETWORKS.glob("*.toml"))
    assert len(files) >= 4
    for path in files:
        net = load_network(path)
        pop = [2] * net.n_classes
        res = mva(net, pop)
        assert np.all(res.throughput > 0), path.name


@pytest.mark.parametrize(("data", "key"), [
    ({"stations": [{"name": "q", "demand": -1.0}]}, "stations[0].demand"),
    ({"stations": [{"name": "q", "kind": "lifo", "demand": 1.0}]}, "stations[0].kind"),
    ({"stations": [{"name": "q", "demand": 1.0, "speed": 2}]}, "stations[0].speed"),
    ({"stations": [{"demand": 1.0}]}, "stations[0].name"),
    ({"network": {"think_time": [1, 2]}, "stations": [{"name": "q", "demand": 1.0}]},
     "network.think_time"),
    ({"stations": []}, "stations"),
])
def test_bad_network_files_name_file_and_key(data, key):
    with pytest.raises(ModelError) as err:
        network_from_mapping(data, file="net.toml")
    assert err.value.file == "net.toml"
    assert err.value.key == key


def test_station_validation():
    with pytest.raises(ModelError, match="exactly one of demand"):
        Station("q", demand=1.0, service_time=1.0)
    with pytest.raises(ModelError, match="needs rate_multiplier"):
        Station("q", "ld", demand=1.0)
    with pytest.raises(ModelError, match="only for kind 'ld'"):
        Station("q", "fcfs", demand=1.0, rate_multiplier=[1, 2])
    with pytest.raises(ModelError, match="population needs 2 entries"):
        mva(ClosedNetwork([Station("q", demand=[1.0, 1.0])]), 3)


def _cli(argv):
    import argparse

    from tavc_sched.cli import mva as cli_mva

    parser = argparse.ArgumentParser(prog="tavc")
    cli_mva.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_json_for_network_and_scenario(capsys):
    import json

    assert _cli(["mva", str(NETWORKS / "two_queues.toml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # hand-derived N = 3 values (test_two_queue_network_by_hand)
    assert out["stations"]["slow"]["jobs"]["queue_length"] == pytest.approx(34 / 15)
    assert out["stations"]["fast"]["jobs"]["throughput"] == pytest.approx(7 / 15)
    assert set(out["stations"]["fast"]["jobs"]) == {"throughput", "response_time",
                                                    "queue_length", "utilisation"}
    scenario = NETWORKS.parent / "scenarios" / "paper_base.toml"
    assert _cli(["mva", str(scenario), "--population", "4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["circuits"]["high"]
    assert [r["n"] for r in rows] == [1, 2, 3, 4]
    # The calibrated model gives t3 within 2 % of the paper's 72 s (calibration target
    # of the spatial layout it was fitted to) and the CLI reports the library's MVA.
    assert rows[2]["t"] == pytest.approx(72.0, rel=0.02)
    from tavc_sched.simulation.scenario import load_scenario
    from tavc_sched.simulation.theory.queueing_model import traversal_times
    assert rows[2]["t"] == pytest.approx(traversal_times(load_scenario(scenario), 4)[0, 3],
                                         rel=1e-12)
    assert rows[0]["c"] == pytest.approx(3600 / rows[0]["t"])


def test_interactive_system_textbook_exercise():
    # Harchol-Balter, "Performance Modeling and Design of Computer Systems" (2013),
    # Exercise 16.1 as solved step by step: N = 3 users, think time Z = 1, one FCFS server
    # with S = 0.5. The MVA recursion R_n = S (1 + Q_{n-1}), X_n = n / (Z + R_n):
    #   n = 1: R = 0.5,                X = 1 / 1.5   = 0.6667, Q = 0.3333
    #   n = 2: R = 0.5 * 1.3333 = 0.6667, X = 2 / 1.6667 = 1.2,    Q = 0.8
    #   n = 3: R = 0.5 * 1.8    = 0.9,    X = 3 / 1.9    = 30/19 = 1.5789
    from tavc_sched.simulation.theory.mva import ClosedNetwork, Station, mva

    net = ClosedNetwork([Station("think", kind="delay", demand=1.0), Station("cpu", kind="fcfs", demand=0.5)])
    res = mva(net, 3, method="exact")
    assert float(np.ravel(res.throughput)[0]) == pytest.approx(30 / 19, rel=1e-12)
    assert float(np.ravel(res.response_time[1])[0]) == pytest.approx(0.9, rel=1e-12)
    # Little's law at the server: Q = X R = 30/19 * 0.9.
    assert float(np.ravel(res.queue_length[1])[0]) == pytest.approx(27 / 19, rel=1e-12)


def test_too_large_a_population_names_the_file_and_key(tmp_path):
    text = (NETWORKS / "interactive.toml").read_text()
    net = tmp_path / "net.toml"
    net.write_text(text.replace("population = 20", "population = 100000000"))
    with pytest.raises(TooLargeError) as info:
        _cli(["mva", str(net)])
    # 1e8 customers, one class: the exact recursion visits 1e8 + 1 population vectors
    assert str(info.value).startswith(f"{net}: network.population: population [100000000]: "
                                      "exact MVA would visit 100,000,001 population vectors")
    with pytest.raises(TooLargeError, match=r"^--population: "):
        _cli(["mva", str(NETWORKS / "interactive.toml"), "--population", "100000000"])


def test_a_population_beyond_the_limit_is_an_input_error_not_a_crash():
    # 10**21 does not fit an int64: it was an OverflowError (exit 3) before
    with pytest.raises(ModelError, match=r"--population: expected at most 1,000,000,000 "
                                         r"customers per class, got 1,000,000,000,000,000,000,000"):
        _cli(["mva", str(NETWORKS / "interactive.toml"), "--method", "schweitzer",
              "--population", str(10**21)])
    net = load_network(NETWORKS / "interactive.toml")
    with pytest.raises(ModelError, match="at most 1,000,000,000 customers"):
        mva(net, 10**9 + 1, method="schweitzer")


def test_the_command_line_gives_its_own_advice(tmp_path, capsys):
    # 301^3 = 27,270,901 population vectors: refused, with the flag to use instead.
    from tavc_sched.cli import main

    net = tmp_path / "n.toml"
    net.write_text('[network]\nname = "n"\npopulation = [300, 300, 300]\n'
                   '[[stations]]\nname = "a"\nkind = "fcfs"\ndemand = [1.0, 1.0, 1.0]\n')
    assert main(["mva", str(net), "--method", "exact"]) == 2
    err = capsys.readouterr().err
    assert "27,270,901" in err and "use --method schweitzer" in err and "method='" not in err
