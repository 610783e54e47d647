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
