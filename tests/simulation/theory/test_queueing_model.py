"""Tests of the circuit queueing model, its parameters and the paper calibration.

Oracle for the circuit MVA: the product-form normalising constant computed by brute
enumeration of the circuit's states (Gordon-Newell / BCMP), X_c(N) = G(N - e_c) / G(N),
which shares no code with the MVA recursion.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from tavc_sched._errors import ModelError
from tavc_sched.simulation.theory.queueing_model import (
    CircuitGeometry,
    CircuitLayout,
    QueueingParams,
    as_layout,
    check_eq10_eq11,
    circuit_geometries,
    circuit_network,
    completion_frequencies,
    first_principles_params,
    mixed_circuit_mva,
    mixed_traversal_table,
    target_service_time,
    traversal_times,
)

PAPER_BASE = Path(__file__).resolve().parents[3] / "models" / "scenarios" / "paper_base.toml"


def normalising_constant(demands, kinds, population, congestion=0.0):
    """G(N) of a product-form network by enumerating per-class station counts.

    Factor per station: queue (PS) n_i! prod_c D_ic^n_ic / n_ic!; delay prod_c
    D_ic^n_ic / n_ic!; congested leg as a PS station with rates alpha(j) = j / (1 + b (j-1)):
    n_i! / prod_j alpha(j) prod_c D_ic^n_ic / n_ic!.
    """
    demands = np.asarray(demands, dtype=float)
    m, c = demands.shape
    per_class = []
    for n in population:
        per_class.append([s for s in itertools.product(range(n + 1), repeat=m) if sum(s) == n])
    total = 0.0
    for combo in itertools.product(*per_class):
        counts = np.array(combo).T   # (M, C)
        term = 1.0
        for i in range(m):
            n_i = int(counts[i].sum())
            term *= math.prod(demands[i, k] ** counts[i, k] / math.factorial(counts[i, k])
                              for k in range(c))
            if kinds[i] == "queue":
                term *= math.factorial(n_i)
            elif congestion > 0:
                term *= math.factorial(n_i) / math.prod(j / (1 + congestion * (j - 1))
                                                        for j in range(1, n_i + 1))
        total += term
    return total


def oracle_throughput(demands, kinds, population, congestion=0.0):
    g = normalising_constant(demands, kinds, population, congestion)
    out = []
    for k in range(len(population)):
        less = list(population)
        less[k] -= 1
        out.append(normalising_constant(demands, kinds, less, congestion) / g
                   if population[k] else 0.0)
    return np.array(out)


LAYOUT = CircuitLayout(
    (CircuitGeometry("a", (0.0, 0.0), (3.0, 4.0), value=2.0),    # 5 m, effective 4 m
     CircuitGeometry("b", (0.0, 0.0), (1.5, 0.0), value=1.0)),   # effective 0.5 m
    QueueingParams(service={"a": {"source": 6.0, "sink": 10.0}}), (0.25,))


# ---------------------------------------------------------------------------------------
# QueueingParams
# ---------------------------------------------------------------------------------------
def test_params_round_trip_and_model_functions():
    p = QueueingParams(distribution="gamma", cv=0.4, congestion=0.2,
                       service={"a": {"source": 6.0}}, provenance="x")
    assert QueueingParams.from_mapping(p.to_mapping(), circuits=["a"]) == p
    assert p.leg_distance((0, 0), (3, 4)) == 4.0
    assert p.leg_distance((0, 0), (0.2, 0)) == 0.0
    assert p.service_mean("a", "source", 0.125) == 12.0        # 6 s x 0.25 / 0.125
    assert p.service_mean("a", "sink", 0.25) == target_service_time()
    assert p.slowdown(1) == 1.0 and p.slowdown(3) == pytest.approx(1.4)


@pytest.mark.parametrize(("data", "key"), [
    ({"distribution": "weibull"}, "queueing.distribution"),
    ({"cv": -0.1}, "queueing.cv"),
    ({"reference_speed": 0}, "queueing.reference_speed"),
    ({"congestoin": 0.1}, "queueing.congestoin"),
    ({"service": {"nope": {"source": 1.0}}}, "queueing.service.nope"),
    ({"service": {"a": {"middle": 1.0}}}, "queueing.service.a.middle"),
    ({"service": {"a": {"sink": "slow"}}}, "queueing.service.a.sink"),
    ({"provenance": 3}, "queueing.provenance"),
])
def test_params_errors_name_file_and_key(data, key):
    with pytest.raises(ModelError) as err:
        QueueingParams.from_mapping(data, file="s.toml", circuits=["a"])
    assert err.value.file == "s.toml"
    assert err.value.key == key


@pytest.mark.parametrize(("distribution", "cv", "expected_cv"), [
    ("lognormal", 0.3, 0.3), ("gamma", 0.5, 0.5), ("exponential", 0.3, 1.0),
    ("deterministic", 0.3, 0.0)])
def test_sample_preserves_mean_and_cv(distribution, cv, expected_cv):
    n = 100_000
    x = QueueingParams(distribution=distribution, cv=cv).sample(
        np.full(n, 4.0), np.random.default_rng(11))
    # Standard error of the mean is 4 cv / sqrt(n) <= 0.013; allow 4 standard errors.
    assert abs(x.mean() - 4.0) < 4 * 4.0 * max(expected_cv, 1e-9) / math.sqrt(n) + 1e-12
    assert x.std() / x.mean() == pytest.approx(expected_cv, abs=0.02)
    zero = QueueingParams(distribution=distribution, cv=cv).sample(
        np.array([0.0, 2.0]), np.random.default_rng(0))
    assert zero[0] == 0.0 and zero.shape == (2,)


# ---------------------------------------------------------------------------------------
# Circuits by MVA
# ---------------------------------------------------------------------------------------
def test_circuit_network_demands_by_hand():
    net = circuit_network(LAYOUT, "a")
    # legs 4 m / 0.25 m/s = 16 s; services 6 s and 10 s as given
    np.testing.assert_allclose(net.demands[:, 0], [16.0, 6.0, 16.0, 10.0])
    assert [s.kind for s in net.stations] == ["delay", "fcfs", "delay", "fcfs"]
    default = circuit_network(LAYOUT, "b")       # no service entry: first-principles default
    np.testing.assert_allclose(default.demands[:, 0],
                               [2.0, target_service_time(), 2.0, target_service_time()])


def test_completion_frequencies_match_product_form():
    n_max = 4
    c = completion_frequencies(LAYOUT, n_max)
    t = traversal_times(LAYOUT, n_max)
    assert c.shape == (2, n_max + 1) and np.all(c[:, 0] == 0) and np.all(np.isnan(t[:, 0]))
    # One robot: no queueing, t = 16 + 6 + 16 + 10 = 48 s, c = 3600 / 48 = 75 per hour.
    assert c[0, 1] == pytest.approx(75.0)
    kinds = ["delay", "queue", "delay", "queue"]
    for n in range(1, n_max + 1):
        x = oracle_throughput([[16.0], [6.0], [16.0], [10.0]], kinds, [n])[0]
        assert c[0, n] == pytest.approx(3600 * x, rel=1e-10)
        assert t[0, n] == pytest.approx(n / x, rel=1e-10)
    assert np.all(np.diff(t[:, 1:], axis=1) > 0)     # interference: t grows with n


def test_congested_legs_match_product_form():
    beta = 0.3
    lay = CircuitLayout(LAYOUT.circuits, QueueingParams(
        congestion=beta, service={"a": {"source": 6.0, "sink": 10.0}}), (0.25,))
    c = completion_frequencies(lay, 3)
    kinds = ["leg", "queue", "leg", "queue"]
    for n in (1, 2, 3):
        x = oracle_throughput([[16.0], [6.0], [16.0], [10.0]], kinds, [n], congestion=beta)[0]
        assert c[0, n] == pytest.approx(3600 * x, rel=1e-10)


def test_mixed_speeds_match_product_form_and_reduce_to_single_speed():
    res = mixed_circuit_mva(LAYOUT, "a", {0.2: 2, 0.3: 1})
    d = np.array([[4 / 0.2, 4 / 0.3], [6 * 1.25, 6 / 1.2], [4 / 0.2, 4 / 0.3],
                  [10 * 1.25, 10 / 1.2]])
    np.testing.assert_allclose(
        res.throughput, oracle_throughput(d, ["delay", "queue", "delay", "queue"], [2, 1]),
        rtol=1e-10)
    one = mixed_circuit_mva(LAYOUT, "a", {0.25: 3})
    assert one.cycle_time[0] == pytest.approx(traversal_times(LAYOUT, 3)[0, 3])


def test_layout_from_raw_mapping_and_speed_errors():
    lay = as_layout({"circuits": [{"name": "a", "source": [0, 0], "sink": [3, 4]}],
                     "robots": [{"name": "x", "speed": 0.2}, {"name": "y", "speed": 0.3}]})
    with pytest.raises(ModelError, match="several speeds"):
        completion_frequencies(lay, 2)
    assert completion_frequencies(lay, 1, speed=0.25)[0, 1] > 0
    with pytest.raises(ModelError, match="no circuit named"):
        circuit_network(lay, "zzz")


# ---------------------------------------------------------------------------------------
# Calibration and Eqs. 10 / 11
# ---------------------------------------------------------------------------------------
def test_target_service_time_by_hand():
    # v/a = 0.25/0.5 = 0.5 s; pi / (45 deg/s) = 4 s; (0.45 + 0.5) m / 0.25 m/s = 3.8 s
    assert target_service_time() == pytest.approx(8.3)
    assert target_service_time(extra=2.0) == pytest.approx(10.3)


def _paper_circuits():
    from tavc_sched.simulation.scenario import load_scenario

    return circuit_geometries(load_scenario(PAPER_BASE).circuits)


def test_calibration_hits_its_target_and_reports_the_prediction():
    paper = _paper_circuits()
    p = first_principles_params(paper, target_traversal_s=72.0)
    cal = p.calibration
    # The target: 3000 traversals in 10 h by six robots, 6 x 36000 s / 3000 = 72 s.
    assert cal["t3_s"] == pytest.approx(72.0, abs=1e-6)
    assert cal["extra_s"] > 0
    lay = CircuitLayout(paper, p, (0.25,))
    t = traversal_times(lay, 6)
    out = check_eq10_eq11(t, [c.value for c in paper])
    # The returned parameters give the recorded prediction in a layout of their own.
    assert out["t4_over_t3"][0] == pytest.approx(cal["t4_over_t3"])
    assert cal["t4_over_t3"] > 1.1
    assert out["eq10"]
    assert out["eq11"]
    raw = first_principles_params(paper)   # no target: nothing fitted
    assert raw.calibration["extra_s"] == 0.0
    assert raw.calibration["t3_s"] == pytest.approx(cal["t_fit_physics_s"])
    assert cal["fit_robots"] == 3


def test_paper_base_file_keeps_the_paper_setup():
    # Its [queueing] table is the spatial fit (tests/simulation/backends/spatial/test_calibration_record.py).
    data = tomllib.loads(PAPER_BASE.read_text())
    assert data["scenario"]["name"] == "paper-base"
    assert [c["value"] for c in data["circuits"]] == [2200.0, 2000.0]
    assert data["robots"] == {"count": 6, "speed": 0.25}


def test_check_eq10_eq11_by_hand():
    # t4/t3 = 1.05 < w ratio 1.1: the 4th on high earns 2200/63 = 34.9 > 2000/60 = 33.3
    t = np.array([[np.nan, 40, 50, 60, 63], [np.nan, 40, 50, 60, 63]])
    out = check_eq10_eq11(t, [2200, 2000])
    assert not out["eq10"] and out["eq11"]
    assert out["eq10_margin"] == pytest.approx((2000 / 60) / (2200 / 63))
    # Eq. 11 fails when the preferred circuit is much slower at n = 3
    t2 = np.array([[np.nan, 40, 50, 70, 90], [np.nan, 40, 50, 60, 80]])
    assert not check_eq10_eq11(t2, [2200, 2000])["eq11"]      # 2200/70 < 2000/60


def test_mixed_traversal_table_rows_match_product_form():
    table = mixed_traversal_table(LAYOUT, {0.2: 2, 0.3: 1})
    # Mixes (slow, fast) with 0..2 slow and 0..1 fast robots, not both zero: (1,0),
    # (2,0), (0,1) give one row each, (1,1), (2,1) two (one per speed): 7 rows per circuit.
    assert len(table) == 2 * 7

    def row(n_slow, n_fast, speed):
        return table[(table.circuit == "a") & (table["n_0.2"] == n_slow)
                     & (table["n_0.3"] == n_fast) & (table.speed == speed)].iloc[0]

    # One slow robot alone, by hand: legs 4 m / 0.2 m/s = 20 s each, services scaled by
    # 0.25 / 0.2 = 1.25 from the 0.25 m/s reference, 7.5 s and 12.5 s: 60 s, 60 per hour.
    alone = row(1, 0, 0.2)
    assert alone.traversal_s == pytest.approx(60.0)
    assert alone.completions_per_hour == pytest.approx(60.0)
    # Two slow and one fast robot: the product-form oracle (no MVA code) gives each
    # class's throughput X; a robot's traversal is robots / X by Little's law.
    d = np.array([[4 / 0.2, 4 / 0.3], [6 * 1.25, 6 / 1.2], [4 / 0.2, 4 / 0.3],
                  [10 * 1.25, 10 / 1.2]])
    x = oracle_throughput(d, ["delay", "queue", "delay", "queue"], [2, 1])
    for speed, robots, x_c in ((0.2, 2, x[0]), (0.3, 1, x[1])):
        r = row(2, 1, speed)
        assert r.robots == robots
        assert r.traversal_s == pytest.approx(robots / x_c, rel=1e-10)
        assert r.completions_per_hour == pytest.approx(3600 * x_c, rel=1e-10)
