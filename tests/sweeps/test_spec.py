"""Sweep files: expansion, validation, point ids and trial seeds."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tavc_sched._errors import ModelError
from tavc_sched.sweeps.spec import Distribution, load_sweep, point_id, trial_seed


def test_grid_is_the_cartesian_product_in_file_order(sweep_dir):
    spec = load_sweep(sweep_dir / "sweep.toml")
    expected = [
        {"learner.epsilon": 0.05, "circuits.high.value": 2000.0},
        {"learner.epsilon": 0.05, "circuits.high.value": 2600.0},
        {"learner.epsilon": 0.2, "circuits.high.value": 2000.0},
        {"learner.epsilon": 0.2, "circuits.high.value": 2600.0},
    ]
    assert [dict(p.params) for p in spec.points] == expected
    assert spec.n_trials == 12
    # Each point's scenario carries its overrides and the sweep's trial length.
    sc = spec.points[3].scenario
    assert (sc.learner.epsilon, sc.circuits[0].value, sc.hours, sc.convergence_hours) == (
        0.2, 2600.0, 0.5, 0.1)
    assert spec.points[0].scenario.circuits[1].value == 2000.0


def test_set_applies_to_every_point(sweep_dir, write):
    text = (sweep_dir / "sweep.toml").read_text() + '\n[set]\n"queueing.congestion" = 0.7\n'
    spec = load_sweep(write(sweep_dir / "s2.toml", text))
    assert {p.scenario.queueing["congestion"] for p in spec.points} == {0.7}


def test_sample_is_seeded_and_within_its_distributions(sweep_dir, write):
    text = """
    [sweep]
    base = "base.toml"
    seed = 4
    hours = 0.5
    [sample]
    n = 40
    "learner.epsilon" = { dist = "uniform", low = 0.0, high = 0.3 }
    "learner.alpha" = { dist = "loguniform", low = 0.01, high = 0.5 }
    "robots.count" = { dist = "integers", low = 2, high = 5 }
    "learner.selection" = { dist = "choice", values = ["epsilon", "softmax"] }
    """
    a = load_sweep(write(sweep_dir / "a.toml", text))
    b = load_sweep(write(sweep_dir / "b.toml", text))
    c = load_sweep(write(sweep_dir / "c.toml", text.replace("seed = 4", "seed = 5")))
    pa = [dict(p.params) for p in a.points]
    assert pa == [dict(p.params) for p in b.points]
    assert pa != [dict(p.params) for p in c.points]
    eps = np.array([p["learner.epsilon"] for p in pa])
    alpha = np.array([p["learner.alpha"] for p in pa])
    counts = {p["robots.count"] for p in pa}
    assert ((eps >= 0) & (eps < 0.3)).all() and ((alpha >= 0.01) & (alpha < 0.5)).all()
    assert counts <= {2, 3, 4, 5} and len(counts) >= 3
    assert {p["learner.selection"] for p in pa} == {"epsilon", "softmax"}
    assert [len(p.scenario.robots) for p in a.points] == [p["robots.count"] for p in pa]


def test_integers_distribution_covers_both_ends():
    rng = np.random.default_rng(1)
    assert {Distribution("integers", 1, 3).draw(rng) for _ in range(300)} == {1, 2, 3}


def test_point_id_depends_on_values_not_on_key_order():
    assert point_id({"a": 1, "b": 2.0}) == point_id({"b": 2.0, "a": 1})
    assert point_id({"a": 1}) != point_id({"a": 1.0})
    assert point_id({"a": 1}) != point_id({"a": 2})


def test_trial_seed_is_a_seed_sequence_of_sweep_seed_point_and_index():
    pid = "0123456789abcdef"
    oracle = np.random.SeedSequence([9, 0x0123456789ABCDEF], spawn_key=(4,))
    got = trial_seed(9, pid, 4)
    assert (got.generate_state(4) == oracle.generate_state(4)).all()
    others = [trial_seed(9, pid, 5), trial_seed(8, pid, 4), trial_seed(9, "0123456789abcdee", 4)]
    for s in others:
        assert not (s.generate_state(4) == oracle.generate_state(4)).all()


@pytest.mark.parametrize(
    ("extra", "key"),
    [
        ('[sweep]\nbase = "base.toml"\nbogus = 1\n', "sweep.bogus"),
        ('[sweep]\nbase = "missing.toml"\n', "sweep.base"),
        ('[sweep]\nbase = "base.toml"\ntrials = 0\n', "sweep.trials"),
        ('[sweep]\nbase = "base.toml"\nhours = -1\n', "sweep.hours"),
        ('[sweep]\nbase = "base.toml"\nhours = 1.0\nconvergence_hours = 2.0\n',
         "sweep.convergence_hours"),
        ('[sweep]\nbase = "base.toml"\nbackend = "warp"\n', "sweep.backend"),
        ('[sweep]\nbase = "base.toml"\noutcomes = ["modal_state", "luck"]\n', "sweep.outcomes[1]"),
        ('[sweep]\nbase = "base.toml"\n[grid]\n"learner.epsilon" = [0.1, 2.0]\n',
         'grid."learner.epsilon"'),
        ('[sweep]\nbase = "base.toml"\n[grid]\n"learner.epsilon" = []\n',
         'grid."learner.epsilon"'),
        ('[sweep]\nbase = "base.toml"\n[grid]\n"circuits.middle.value" = [1.0]\n',
         'grid."circuits.middle.value"'),
        ('[sweep]\nbase = "base.toml"\n[grid]\n"learner.epsilon" = [0.1]\n'
         '[sample]\nn = 2\n', "sample"),
        ('[sweep]\nbase = "base.toml"\n[sample]\nn = 2\n'
         '"learner.epsilon" = { dist = "normal", low = 0, high = 1 }\n',
         'sample."learner.epsilon".dist'),
        ('[sweep]\nbase = "base.toml"\n[sample]\nn = 2\n'
         '"learner.epsilon" = { dist = "uniform", low = 0.5, high = 0.1 }\n',
         'sample."learner.epsilon".high'),
        ('[sweep]\nbase = "base.toml"\n[grid]\n"scenario.hours" = [1.0]\n',
         'grid."scenario.hours"'),
        ('[sweep]\nbase = "base.toml"\n[convergence]\nband_pct = 0\n', "convergence.band_pct"),
    ],
)
def test_bad_sweep_files_name_file_and_key(sweep_dir, write, extra, key):
    path = write(sweep_dir / "bad.toml", extra)
    with pytest.raises(ModelError) as info:
        load_sweep(path)
    assert info.value.file == str(path)
    assert info.value.key == key


@pytest.mark.parametrize("name", ["../../x", "a/b", "..", "back\\slash", "tab\there"])
def test_a_sweep_name_is_a_plain_file_name_not_a_path(sweep_dir, write, name):
    text = (sweep_dir / "sweep.toml").read_text().replace('"tiny-sweep"', json.dumps(name))
    with pytest.raises(ModelError) as info:
        load_sweep(write(sweep_dir / "bad.toml", text))
    assert info.value.key == "sweep.name" and "a plain file name" in str(info.value)


def test_the_default_convergence_keeps_its_share_of_the_trial(sweep_dir, write):
    # base.toml: 0.25 h of 1 h converge; with hours = 0.5 and no convergence_hours the
    # stable window starts at 0.25 x 0.5 / 1 = 0.125 h (it was min(0.25, 0.5) = 0.25).
    text = (sweep_dir / "sweep.toml").read_text().replace("convergence_hours = 0.1\n", "")
    spec = load_sweep(write(sweep_dir / "short.toml", text))
    assert spec.convergence_hours == pytest.approx(0.125)
    assert spec.points[0].scenario.convergence_hours == pytest.approx(0.125)


def test_a_default_convergence_that_does_not_fit_says_where_it_comes_from(
        tmp_path, two_circuit_scenario, write):
    # The base converges for its whole trial (1 of 1 h): scaled to 0.5 h it is 0.5 h.
    write(tmp_path / "base.toml", two_circuit_scenario(
        "hours = 1.0\nconvergence_hours = 1.0", robots=2, queueing='distribution = "exponential"'))
    path = write(tmp_path / "s.toml", '[sweep]\nbase = "base.toml"\nhours = 0.5\n')
    with pytest.raises(ModelError) as info:
        load_sweep(path)
    assert info.value.key == "sweep.convergence_hours"
    assert ("got 0.5 (the default: the base scenario's convergence_hours = 1 of its 1 h, "
            "scaled to hours = 0.5; set [sweep] convergence_hours)") in str(info.value)
