"""A class without jobs has no time under identical or uniform machines: refused, not 1."""

import pytest

from tavc_sched._errors import ModelError
from tavc_sched.model.io import problem_from_mapping


@pytest.mark.parametrize("kind", ["identical", "uniform"])
def test_a_class_without_jobs_is_refused(kind):
    problem = problem_from_mapping({
        "machines": [{"name": "M1"}, {"name": "M2"}],
        "classes": [{"name": "a", "value": 1.0}, {"name": "b", "value": 1.0}],
        "jobs": [{"name": "J1", "class": "a", "work": 2.0, "weight": 1.0}],
        "interaction": {"kind": kind},
    })
    assert problem.interaction.class_time(problem, 0, 0, (0, None)) == 2.0
    with pytest.raises(ModelError, match="'b' has no jobs") as err:
        problem.interaction.class_time(problem, 1, 0, (1, None))
    assert err.value.key == "classes[1]"


def test_a_speed_the_kind_ignores_is_refused():
    rows = {"machines": [{"name": "M1", "speed": 2.0}, {"name": "M2"}],
            "jobs": [{"name": "J1", "work": 2.0}], "interaction": {"kind": "identical"}}
    with pytest.raises(ModelError, match="only by kind = 'uniform'") as err:
        problem_from_mapping(rows)
    assert err.value.key == "machines[0].speed"
    # Uniform machines use it: p / s = 2 / 2 = 1 on M1.
    uniform = problem_from_mapping({**rows, "interaction": {"kind": "uniform"}})
    assert uniform.time(0, 0, (0, None)) == 1.0
    # A speed of 1 changes nothing (dump_problem writes it for every machine).
    problem_from_mapping({**rows, "machines": [{"name": "M1", "speed": 1.0}, {"name": "M2"}]})
