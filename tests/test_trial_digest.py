"""The digests of pinned trial logs see every value and nothing else."""

from __future__ import annotations

import numpy as np
import pandas as pd
from trial_digest import table_digest


def test_a_one_ulp_change_or_a_new_row_changes_the_digest():
    frame = pd.DataFrame({"t": [0.1, 0.2], "robot": [1, 2], "kind": ["a", None]})
    base = table_digest(frame)
    nudged = frame.assign(t=[0.1, np.nextafter(0.2, 1.0)])
    assert table_digest(nudged) != base
    assert table_digest(frame.assign(robot=[1, 3])) != base
    assert table_digest(frame.assign(kind=["a", "b"])) != base
    assert table_digest(pd.concat([frame, frame.iloc[:1]], ignore_index=True)) != base
    assert table_digest(frame.rename(columns={"t": "time"})) != base


def test_a_string_dtype_of_another_pandas_keeps_the_digest():
    frame = pd.DataFrame({"kind": ["a", "b"], "q": [1.5, -2.0]})
    assert table_digest(frame.astype({"kind": "string"})) == table_digest(frame)
    # an int column stored as float is a change of result, and is seen
    assert table_digest(frame.assign(q=[1, -2])) != table_digest(frame.assign(q=[1.0, -2.0]))
