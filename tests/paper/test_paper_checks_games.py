import pytest

from paper_checks import check_slots, check_tables5_6
from paper_checks._framework import Context


@pytest.mark.parametrize("module", [check_tables5_6, check_slots])
def test_paper_checks_hold(module, tmp_path):
    # The analysis is deterministic and must come out as the paper says. Claims marked
    # "(played)" are simulation outcomes reported by `tavc reproduce` as they come out;
    # tests/simulation/test_play.py tests the dynamics behind them.
    res = module.run(Context(out=tmp_path, quick=True))
    analysed = [c for c in res.claims if not c.source.endswith("(played)")]
    assert analysed and not [c for c in analysed if c.failed], [c for c in analysed if c.failed]
    assert {c.verdict for c in analysed} <= {"pass", "info"}


def test_tables5_6_claims_content(tmp_path):
    res = check_tables5_6.run(Context(out=tmp_path, quick=True))
    by = {c.statement: c for c in res.claims}
    assert by["unique pure equilibrium (robots defect to k2)"].ours == "[k2, k2]"
    assert "(0.5, 0.5)" in by["mixed equilibrium"].ours
    for path in res.figures.values():
        assert open(path, "rb").read(4) == b"\x89PNG"
