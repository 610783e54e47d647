"""Tests of scenario loading, validation, extends, overrides and round trips."""

from __future__ import annotations

import copy
import textwrap

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from layouts import two_circuits

from tavc_sched._errors import ModelError
from tavc_sched.simulation.scenario import LearnerSpec, Scenario, load_scenario


def write(path, text):
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture
def base(tmp_path, two_circuit_scenario):
    text = two_circuit_scenario(
        'name = "base"\nhours = 10.0\nconvergence_hours = 2.5\nseed = 7', robots=6,
        arena="width = 12.0\nheight = 8.0",
        queueing='distribution = "lognormal"\ncv = 0.3\ncongestion = 0.2')
    return write(tmp_path / "base.toml", text)


MINIMAL = {
    "circuits": two_circuits(),
    "robots": {"count": 6, "speed": 0.25},
}


def test_load_and_defaults(base):
    sc = load_scenario(base)
    assert sc.name == "base" and sc.hours == 10.0 and sc.convergence_hours == 2.5 and sc.seed == 7
    assert sc.circuit_names == ("high", "low")
    assert [r.name for r in sc.robots] == ["r1", "r2", "r3", "r4", "r5", "r6"]
    # round-robin start sinks
    assert [r.start for r in sc.robots] == ["high", "low"] * 3
    # the paper's learning parameters are the defaults
    assert sc.learner == LearnerSpec(kind="q", epsilon=0.1)
    assert (sc.learner.alpha, sc.learner.gamma, sc.learner.q_init) == (0.1, 0.95, (-0.1, 0.1))
    assert sc.queueing_params.congestion == 0.2
    assert sc.file == str(base)


def test_extends_deep_merges_tables_and_replaces_arrays(base, tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    child = write(
        sub / "child.toml",
        """
        extends = "../base.toml"
        [scenario]
        name = "child"
        [learner]
        selection = "softmax"
        [queueing]
        cv = 0.5
        [[robots]]
        name = "fast"
        speed = 0.3
        group = "fast"
        [[events]]
        at_hours = 1.0
        kind = "remove_robot"
        robot = "fast"
        """,
    )
    sc = load_scenario(child)
    assert sc.name == "child" and sc.hours == 10.0 and sc.seed == 7  # merged [scenario]
    assert sc.learner.selection == "softmax" and sc.learner.epsilon == 0.1  # merged [learner]
    assert sc.queueing["cv"] == 0.5 and sc.queueing["congestion"] == 0.2
    assert [r.name for r in sc.robots] == ["fast"]  # robots replaced as a whole
    assert sc.events[0].robot == "fast"


def test_extends_chain_and_cycle(base, tmp_path):
    write(tmp_path / "mid.toml", 'extends = "base.toml"\n[scenario]\nhours = 5.0\n')
    write(tmp_path / "top.toml", 'extends = "mid.toml"\n[scenario]\nname = "top"\n')
    sc = load_scenario(tmp_path / "top.toml")
    assert (sc.name, sc.hours, sc.seed) == ("top", 5.0, 7)
    write(tmp_path / "a.toml", 'extends = "b.toml"\n')
    write(tmp_path / "b.toml", 'extends = "a.toml"\n')
    with pytest.raises(ModelError, match="cycle"):
        load_scenario(tmp_path / "a.toml")
    write(tmp_path / "c.toml", 'extends = "missing.toml"\n')
    with pytest.raises(ModelError, match="extends"):
        load_scenario(tmp_path / "c.toml")


@pytest.mark.parametrize(
    ("patch", "key"),
    [
        ({"colour": 1}, "colour"),
        ({"scenario": {"hours": -1.0}}, "scenario.hours"),
        ({"scenario": {"hours": float("nan")}}, "scenario.hours"),
        ({"scenario": {"hours": 1.0, "convergence_hours": 2.0}}, "scenario.convergence_hours"),
        ({"scenario": {"seed": 1.5}}, "scenario.seed"),
        ({"arena": {"width": 0}}, "arena.width"),
        ({"robots": {"count": 2, "speed": -0.25}}, "robots.speed"),
        ({"robots": {"count": True, "speed": 0.25}}, "robots.count"),
        ({"robots": {"count": 2, "speed": 0.25, "colour": "red"}}, "robots.colour"),
        ({"robots": [{"name": "a", "speed": 0.2}, {"name": "a", "speed": 0.2}]}, "robots[1].name"),
        ({"robots": [{"name": "a", "speed": 0.2, "start": "mid"}]}, "robots[0].start"),
        ({"learner": {"kind": "deep"}}, "learner.kind"),
        ({"learner": {"epsilon": 1.5}}, "learner.epsilon"),
        ({"learner": {"tau": 0.0}}, "learner.tau"),
        ({"learner": {"q_init": [0.1, -0.1]}}, "learner.q_init"),
        ({"learner": {"selection": "greedy"}}, "learner.selection"),
        ({"learner": {"kind": "fixed"}}, "learner.counts"),
        ({"learner": {"kind": "fixed", "counts": {"mid": 3}}}, "learner.counts.mid"),
        ({"learner": {"kind": "q", "counts": [3, 3]}}, "learner.counts"),
        ({"events": [{"at_hours": 1.0, "kind": "explode"}]}, "events[0].kind"),
        ({"events": [{"at_hours": 1.0, "kind": "remove_robot"}]}, "events[0]"),
        ({"events": [{"at_hours": 1.0, "kind": "remove_robot", "robot": "zz"}]}, "events[0].robot"),
        ({"events": [{"at_hours": 1.0, "kind": "remove_robot", "circuit": "mid"}]}, "events[0].circuit"),
        ({"events": [{"at_hours": -1.0, "kind": "set_value", "circuit": "high", "value": 1}]}, "events[0].at_hours"),
        ({"events": [{"at_hours": 1.0, "kind": "add_robot"}]}, "events[0].speed"),
        ({"events": [{"at_hours": 1.0, "kind": "add_robot", "speed": 0.2, "value": 3}]}, "events[0].value"),
        ({"queueing": {"cvv": 0.3}}, "queueing.cvv"),
        ({"queueing": {"service": {"mid": {"source": 1.0}}}}, "queueing.service.mid"),
    ],
)
def test_bad_input_names_file_and_key(patch, key):
    data = copy.deepcopy(MINIMAL)
    for name, value in patch.items():
        if isinstance(value, dict) and isinstance(data.get(name), dict) and name != "robots":
            data[name].update(value)
        else:
            data[name] = value
    with pytest.raises(ModelError) as info:
        Scenario.from_mapping(data, file="x.toml")
    assert info.value.file == "x.toml"
    assert info.value.key == key, str(info.value)


def test_bad_circuit_entries():
    for circuit, key in (
        ({"name": "a", "value": 1.0, "source": [1.0, 1.0]}, "circuits[0].sink"),
        ({"name": "a", "value": 1.0, "source": [1.0, 1.0], "sink": [13.0, 1.0]}, "circuits[0].sink[0]"),
        ({"name": "a", "value": -1.0, "source": [1.0, 1.0], "sink": [2.0, 1.0]}, "circuits[0].value"),
        ({"name": "a", "value": "big", "source": [1.0, 1.0], "sink": [2.0, 1.0]}, "circuits[0].value"),
        ({"name": "a", "value": 1.0, "source": [1.0], "sink": [2.0, 1.0]}, "circuits[0].source"),
    ):
        with pytest.raises(ModelError) as info:
            Scenario.from_mapping({**MINIMAL, "circuits": [circuit]}, file="f.toml")
        assert info.value.key == key
    with pytest.raises(ModelError, match="circuits"):
        Scenario.from_mapping({"robots": {"count": 1, "speed": 0.2}})


def test_invalid_toml_names_the_file(tmp_path):
    p = write(tmp_path / "bad.toml", "[scenario\n")
    with pytest.raises(ModelError) as info:
        load_scenario(p)
    assert info.value.file == str(p)


def test_overrides_by_name_index_and_count():
    sc = Scenario.from_mapping(MINIMAL)
    new = sc.with_overrides(
        {
            "learner.epsilon": 0.2,
            "circuits.high.value": 2400.0,
            "circuits[1].sink": [9.0, 1.0],
            "robots.count": 4,
            "queueing.cv": 0.4,
            "scenario.hours": 5.0,
        }
    )
    assert new.learner.epsilon == 0.2
    assert new.circuits[0].value == 2400.0 and new.circuits[1].sink == (9.0, 1.0)
    assert len(new.robots) == 4 and new.queueing["cv"] == 0.4 and new.hours == 5.0
    assert sc.learner.epsilon == 0.1 and len(sc.robots) == 6  # the original is unchanged
    with pytest.raises(ModelError, match="learner.epsilon"):
        sc.with_overrides({"learner.epsilon": -1.0})
    with pytest.raises(ModelError, match="circuits.mid.value"):
        sc.with_overrides({"circuits.mid.value": 1.0})
    with pytest.raises(ModelError, match="learner.epsilonn"):
        sc.with_overrides({"learner.epsilonn": 0.1})


def test_to_mapping_round_trip(base):
    sc = load_scenario(base).with_overrides(
        {"events": [{"at_hours": 0.0, "kind": "remove_robot", "circuit": "high"},
                    {"at_hours": 1.0, "kind": "add_robot", "speed": 0.3, "name": "n1"},
                    {"at_hours": 2.0, "kind": "set_value", "circuit": "low", "value": 2100.0}],
         "learner": {"kind": "fixed", "counts": {"high": 3, "low": 3}}}
    )
    again = Scenario.from_mapping(sc.to_mapping())
    assert again == sc
    assert again.learner.counts == (3, 3)
    assert [e.kind for e in again.events] == ["remove_robot", "add_robot", "set_value"]
    import tomli_w

    # the mapping is TOML-ready
    assert "remove_robot" in tomli_w.dumps(sc.to_mapping())


def test_events_sorted_by_time_stably():
    data = {
        **MINIMAL,
        "events": [
            {"at_hours": 2.0, "kind": "set_value", "circuit": "low", "value": 1.0},
            {"at_hours": 1.0, "kind": "set_value", "circuit": "high", "value": 1.0},
            {"at_hours": 1.0, "kind": "set_value", "circuit": "low", "value": 2.0},
        ],
    }
    sc = Scenario.from_mapping(data)
    assert [(e.at_hours, e.circuit) for e in sc.events] == [(1.0, "high"), (1.0, "low"), (2.0, "low")]
    assert sc.events[0].at_s == 3600.0


def test_spatial_table_kept():
    sc = Scenario.from_mapping({**MINIMAL, "spatial": {"dt": 0.1}})
    assert sc.spatial == {"dt": 0.1}


def test_spatial_table_validated_by_its_owner():
    pytest.importorskip("tavc_sched.simulation.backends.spatial.params")
    with pytest.raises(ModelError) as info:
        Scenario.from_mapping({**MINIMAL, "spatial": {"dtt": 0.1}}, file="s.toml")
    assert info.value.key == "spatial.dtt"

_coord = st.floats(0.0, 8.0, allow_nan=False)
_circuit = st.fixed_dictionaries(
    {"value": st.floats(0.0, 1e4, allow_nan=False), "source": st.tuples(_coord, _coord),
     "sink": st.tuples(_coord, _coord)}
)


@settings(max_examples=50, deadline=None)
@given(
    circuits=st.lists(_circuit, min_size=1, max_size=3),
    speeds=st.lists(st.floats(0.05, 2.0, allow_nan=False), min_size=0, max_size=5),
    eps=st.floats(0.0, 1.0, allow_nan=False),
)
def test_round_trip_and_overrides_property(circuits, speeds, eps):
    data = {
        "circuits": [
            {"name": f"c{i}", "value": c["value"], "source": list(c["source"]), "sink": list(c["sink"])}
            for i, c in enumerate(circuits)
        ],
        "robots": [{"name": f"x{i}", "speed": v} for i, v in enumerate(speeds)],
        "learner": {"epsilon": eps},
    }
    sc = Scenario.from_mapping(data)
    assert Scenario.from_mapping(sc.to_mapping()) == sc
    assert [r.start for r in sc.robots] == [f"c{i % len(circuits)}" for i in range(len(speeds))]
    new = sc.with_overrides({"circuits.c0.value": 1.5, "learner.epsilon": 1.0 - eps})
    assert new.circuits[0].value == 1.5 and new.learner.epsilon == 1.0 - eps
    assert new.circuits[1:] == sc.circuits[1:]
