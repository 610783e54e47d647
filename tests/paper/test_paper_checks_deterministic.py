"""Verdicts of the deterministic paper checks, and the trial directories of the checks.

``tests/paper/test_reproduce.py`` accepts either exit status of ``tavc reproduce`` (a paper
claim may fail in a quick run); the checks below need no simulation, so their verdicts
are fixed and a wrong one is a bug.
"""

from paper_checks import _experiments, check_backends, check_calibration, check_errata
from paper_checks._framework import Context


def test_every_erratum_is_confirmed(tmp_path):
    res = check_errata.run(Context(out=tmp_path, quick=True))
    assert len(res.claims) == 9
    assert [c for c in res.claims if c.verdict != "erratum"] == []
    # Table 4's own 3:0 figures (2.7 +- 4.1 vs 1.7 +- 0.6, n = 15): pooled s 2.930,
    # standard error 2.930 sqrt(2/15) = 1.070, t = 1.0 / 1.070 = 0.935 on 28 df.
    sig = res.tables["table4_significance"].set_index("state")
    assert abs(sig.loc["3:0", "t"] - 0.935) < 0.002
    assert 0.17 < sig.loc["3:0", "p_one_sided"] < 0.19
    # Labels come from the games' strategy names, as printed in the paper.
    assert res.tables["eq14_vs_table5"]["allocation"].tolist() == [
        "[k1, k1]", "[k1, k2]", "[k2, k1]", "[k2, k2]"]


def test_calibration_verdicts(tmp_path):
    res = check_calibration.run(Context(out=tmp_path, quick=True))
    assert {c.verdict for c in res.claims} <= {"pass", "info"}
    by_source = {c.source: c for c in res.claims}
    assert by_source["Eq. 10"].verdict == "pass" and by_source["Eq. 10"].must_hold
    assert by_source["Eq. 11"].verdict == "pass" and by_source["Eq. 11"].must_hold
    assert not res.failed


def test_trial_directories_of_main_and_cross_runs_differ(tmp_path):
    for quick in (True, False):
        ctx = Context(out=tmp_path, quick=quick)
        names = {_experiments.trials_dir(ctx, "spatial"),
                 _experiments.trials_dir(ctx, "spatial", cross=True)}
        assert len(names) == 2


def test_cross_backend_run_reuses_no_main_run_directory(tmp_path, monkeypatch):
    # Regression: `reproduce --quick` on one backend, then `--only backends` on the other,
    # stored the other backend's cross run where the main quick run of that backend lives
    # (other trials and hours), and the trial store refused it. Tiny runs, same layout.
    monkeypatch.setattr(_experiments, "QUICK_TRIALS", 2)
    monkeypatch.setitem(_experiments.QUICK_HOURS, "base", 0.3)
    monkeypatch.setitem(check_backends.OTHER_RUN, True, (2, 0.2))
    for backend in ("queueing", "spatial"):
        res = check_backends.run(Context(out=tmp_path, quick=True, backend=backend, jobs=1))
        assert res.claims
    stores = sorted(p.relative_to(tmp_path / "trials").parts[:2]
                    for p in (tmp_path / "trials").glob("*/*"))
    kinds = [(b, name.rsplit("-", 1)[0]) for b, name in stores]
    assert kinds == [("queueing", "cross-quick"), ("queueing", "quick"),
                     ("spatial", "cross-quick"), ("spatial", "quick")]
