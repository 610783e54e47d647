"""Loading, round trips and one test per kind of bad input."""

import math
import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tavc_sched._errors import ModelError
from tavc_sched.cli import main
from tavc_sched.model import dump_problem, load_problem, model_path, problem_from_mapping

# Problem files: models/paper and models/teaching (the other folders hold other kinds).
SHIPPED = sorted(p for folder in ("paper", "teaching")
                 for p in (Path(model_path("paper/table5.toml")).parent.parent / folder).glob("*.toml"))

BASE = {
    "machines": [{"name": "m1"}, {"name": "m2"}],
    "classes": [{"name": "k1", "value": 1.0}, {"name": "k2", "value": 1.0}],
    "jobs": [{"name": "J1", "class": "k1", "work": 2.0}],
    "interaction": {"kind": "count", "times": {"k1": [1.0, 2.0], "k2": [1.0, 3.0]}},
}


def _with(path: str, value):
    import copy

    data = copy.deepcopy(BASE)
    node = data
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[int(k)] if k.isdigit() else node[k]
    last = keys[-1]
    if value is _DELETE:
        del node[int(last) if last.isdigit() else last]
    elif last.isdigit():
        node[int(last)] = value
    else:
        node[last] = value
    return data


_DELETE = object()


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shipped_problem_loads_and_round_trips(path, tmp_path):
    if "scenario" in path.parent.name or "network" in path.parent.name:
        pytest.skip("not a problem file")
    p = load_problem(path)
    out = tmp_path / "again.toml"
    dump_problem(p, out)
    q = load_problem(out)
    assert q.interaction.to_mapping(q) == p.interaction.to_mapping(p)
    # Not only the serialiser against itself: every field, and the times it implies.
    assert (q.machines, q.classes, q.jobs) == (p.machines, p.classes, p.jobs)
    for i in range(p.n):
        for j in range(p.m):
            alone = tuple(i if jj == j else None for jj in range(p.m))
            assert q.time(i, j, alone) == p.time(i, j, alone)


@pytest.mark.parametrize(
    ("data", "key", "fragment"),
    [
        (_with("machines.0.colour", "red"), "machines[0].colour", "unknown key"),
        (_with("extra", 1), "extra", "unknown key"),
        (_with("machines.0.speed", "fast"), "machines[0].speed", "expected a number"),
        (_with("machines.0.speed", float("nan")), "machines[0].speed", "positive finite"),
        (_with("jobs.0.work", -1.0), "jobs[0].work", "positive"),
        (_with("jobs.0.work", 0.0), "jobs[0].work", "positive"),
        (_with("jobs.0.weight", float("inf")), "jobs[0].weight", "positive finite"),
        (_with("interaction.times.k1", [1.0, float("nan")]), "interaction.times.k1[1]", "finite"),
        (_with("interaction.times.k1", [1.0, -2.0]), "interaction.times.k1[1]", "positive"),
        (_with("interaction.times.k1", [1.0]), "interaction.times.k1", "expected 2 entries"),
        (_with("interaction.times.k2", _DELETE), "interaction.times", "missing class 'k2'"),
        (_with("interaction.times.k3", [1.0, 1.0]), "interaction.times.k3", "unknown class"),
        (_with("jobs.0.class", "k9"), "jobs[0].class", "unknown class"),
        (_with("machines.1.name", "m1"), "machines[1].name", "duplicate"),
        (_with("interaction.kind", "quantum"), "interaction.kind", "unknown kind"),
        (_with("machines", {"name": "m1"}), "machines", "array of tables"),
        (_with("interaction.allow_idle", "yes"), "interaction.allow_idle", "true or false"),
    ],
)
def test_bad_input_names_file_key_and_expectation(tmp_path, data, key, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(data))
    with pytest.raises(ModelError) as err:
        load_problem(path)
    assert err.value.file == str(path)
    assert err.value.key == key
    assert fragment in err.value.reason


def _table5_mapping():
    return tomllib.loads(Path(model_path("paper/table5.toml")).read_text())


def test_table_missing_an_allocation():
    data = _table5_mapping()
    data["interaction"]["entries"].pop()
    with pytest.raises(ModelError, match=r"misses 1 of 4 allocations, for example \[k2, k2\]"):
        problem_from_mapping(data, file="t5.toml")


def test_table_wrong_number_of_times():
    data = _table5_mapping()
    data["interaction"]["entries"][0]["times"] = [3.0]
    with pytest.raises(ModelError, match="expected 2 times"):
        problem_from_mapping(data, file="t5.toml")


def test_table_idle_entry_without_allow_idle():
    data = _table5_mapping()
    data["interaction"]["entries"].append({"allocation": ["k1", "idle"], "times": [1.0, 0.0]})
    with pytest.raises(ModelError, match="allow_idle"):
        problem_from_mapping(data, file="t5.toml")


def test_table_duplicate_allocation():
    data = _table5_mapping()
    data["interaction"]["entries"].append(dict(data["interaction"]["entries"][0]))
    with pytest.raises(ModelError, match="duplicate allocation"):
        problem_from_mapping(data, file="t5.toml")


def test_not_toml_and_not_utf8(tmp_path):
    bad = tmp_path / "x.toml"
    bad.write_text("machines = [")
    with pytest.raises(ModelError, match="not valid TOML"):
        load_problem(bad)
    bad.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ModelError, match="UTF-8"):
        load_problem(bad)


def test_cli_validate_reports_error_in_one_line(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(_with("jobs.0.work", -1.0)))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "jobs[0].work" in err and str(path) in err
    assert main(["validate", str(model_path("paper/table5.toml"))]) == 0


# Generated malformed files: any mutation of a valid mapping either loads or raises
# ModelError -- never another exception.
_scalar = st.one_of(
    st.none().map(lambda _: "x"),
    st.integers(-3, 3),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=3),
    st.booleans(),
    st.lists(st.floats(-2, 5), max_size=3),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
)
_paths = st.sampled_from(
    [
        "machines.0.name", "machines.0.speed", "classes.0.value", "classes.1.name", "jobs.0.class",
        "jobs.0.work", "jobs.0.weight", "interaction.kind", "interaction.times", "interaction.times.k1",
        "interaction.times.k2", "interaction.allow_idle", "machines", "jobs", "classes", "interaction",
    ]
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(path=_paths, value=_scalar)
def test_mutated_files_only_ever_raise_model_error(path, value):
    data = _with(path, value)
    try:
        p = problem_from_mapping(data, file="fuzz.toml")
    except ModelError as exc:
        assert str(exc).startswith("fuzz.toml")
    else:
        for j in range(p.m):
            for i in range(p.n):
                alloc = tuple(i if jj == j else None for jj in range(p.m))
                assert math.isfinite(p.time(i, j, alloc)) and p.time(i, j, alloc) > 0
