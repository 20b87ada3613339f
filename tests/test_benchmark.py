"""The FTC benchmark (ftcbed/benchmark/): suites locked by hash, strict suite files,
deterministic cases flown once, outcomes (failed is never 'not surviving'), survival
intervals per cell, the paired comparison's statistics against independent tools, a
reproducible result hash, the CLI's exits."""
from __future__ import annotations

import json
import math
import shutil

import pytest

from benchmark_fixtures import TINY_SUITE, tiny_suite
from ftcbed.benchmark import score as B
from ftcbed.benchmark import suite as S
from ftcbed.scenario.config import ConfigError


# ---------------------------------------------------------------- suites

def test_packaged_suite_matches_its_lock_and_a_changed_copy_is_refused(tmp_path, monkeypatch):
    s = S.load_suite("ftc-uav-v1")
    assert s.sha256 == S.locked_hashes()["ftc-uav-v1"] == S.sha256_file(s.path)
    d = S.describe(s)
    assert set(d["airframes"]) >= {"aerosonde", "c172x", "j3cub"}
    # the same file with one byte changed, as if edited in the package
    pkg = tmp_path / "suites"
    pkg.mkdir()
    shutil.copy(S.LOCK_FILE, pkg / "SHA256SUMS")
    (pkg / "ftc-uav-v1.yaml").write_text(s.path.read_text().replace("seeds: [1, 2]", "seeds: [1, 3]"))
    monkeypatch.setattr(S, "SUITES_DIR", pkg.resolve())
    monkeypatch.setattr(S, "LOCK_FILE", pkg / "SHA256SUMS")
    with pytest.raises(ConfigError, match="never changes under its name"):
        S.load_suite("ftc-uav-v1")


def test_unknown_key_in_a_suite_names_file_and_line(tmp_path):
    p = tmp_path / "tiny-v1.yaml"
    p.write_text(TINY_SUITE.replace("    seeds: [1, 2]\n", "    seeds: [1, 2]\n    sedes: 3\n"))
    with pytest.raises(ConfigError) as e:
        S.load_suite(str(p))
    assert f"{p}:" in str(e.value) and "sedes" in str(e.value)
    line = TINY_SUITE.count("\n", 0, TINY_SUITE.index("    seeds: [1, 2]")) + 2
    assert f"{p}:{line}" in str(e.value)


def test_deterministic_cases_are_flown_once_and_seeded_ones_per_seed():
    s = S.load_suite("ftc-uav-v1")
    cs = S.cases(s, "quick")
    for c in cs:
        if c.wind == "calm" and c.sensors == "truth":
            assert c.deterministic and c.seeds == (1,)
        else:
            assert not c.deterministic and c.seeds == (1, 2)
    d = S.describe(s)["tiers"]["quick"]
    assert d["flights_per_law"] == sum(len(c.seeds) for c in cs) == 45


# ---------------------------------------------------------------- outcomes and cells

def _row(outcome_status, seed=1, rms=1.0, case="a/f/s/t20/calm/truth"):
    return {"case": case, "airframe": "a", "fault": "f", "severity": "s", "onset_s": 20.0,
            "wind": "calm", "sensors": "truth", "deterministic": False, "seed": seed,
            "run_id": str(seed), "status": outcome_status, "outcome": B.outcome(outcome_status),
            "exit_time_s": 1.0, **{k: (rms if k == "post_fault.e1_rms_deg" else 0.5)
                                   for k in B.SCORED}}


def test_a_timeout_is_failed_never_not_surviving():
    assert B.outcome("timeout") == B.outcome("error") == B.outcome("worker_died") == "failed"
    assert B.outcome("stall") == B.outcome("controller_error") == "lost"
    rows = [_row("completed", 1), _row("completed", 2), _row("timeout", 3), _row("stall", 4)]
    (c,) = B.scorecard(rows)
    assert (c["survived"], c["lost"], c["failed"]) == (2, 1, 1)
    assert c["survival"] == pytest.approx(2 / 3)          # over the judged flights only
    assert c["failed_as"] == ["timeout"] and c["lost_as"] == ["stall"]
    assert B.aggregate([c])["incomplete"] is True


def test_wilson_interval_of_a_cell_matches_statsmodels_formula():
    # Wilson score interval, independent closed form (Agresti & Coull 1998, eq. 2)
    rows = [_row("completed", i) for i in range(7)] + [_row("diverged", 10 + i) for i in range(3)]
    (c,) = B.scorecard(rows)
    n, p, z = 10, 0.7, 1.959963984540054
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert c["survival_ci"] == pytest.approx([centre - half, centre + half], abs=1e-12)


def test_sign_test_matches_scipy_binomtest():
    from scipy.stats import binomtest
    for k, n in ((0, 5), (2, 10), (7, 9), (15, 30), (1, 1)):
        assert B.sign_test_p(k, n - k) == pytest.approx(binomtest(k, n, 0.5).pvalue, rel=1e-12)


def _doc(rows, ctrl):
    return {"suite": "x", "suite_sha256": "h", "tier": "quick", "controller": ctrl, "rows": rows}


def test_paired_comparison_pairs_by_case_and_seed():
    a = _doc([_row("completed", s, rms=1.0 + 0.1 * s) for s in range(1, 9)], "A")
    # b: lower by 0.2 on every pair, and listed in another order: pairing is by key
    b = _doc([_row("completed", s, rms=0.8 + 0.1 * s) for s in reversed(range(1, 9))], "B")
    d = B.compare_results(a, b)
    st = d["metrics"]["post_fault.e1_rms_deg"]
    assert st["n"] == 8 and st["mean_diff"] == pytest.approx(-0.2)
    assert st["b_lower"] == 8 and st["sign_test_p"] == pytest.approx(2 / 2 ** 8)
    assert st["ci_low"] == pytest.approx(-0.2) and st["ci_high"] == pytest.approx(-0.2)
    with pytest.raises(ValueError, match="different suites"):
        B.compare_results(a, dict(b, tier="standard"))


# ---------------------------------------------------------------- end to end (ideal plant)

@pytest.fixture(scope="module")
def tiny_results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tiny")
    s = S.load_suite(str(tiny_suite(folder)))
    out = {}
    for law in ("pid", "proposed"):
        out[law] = B.run_benchmark(s, "quick", law, folder / law, jobs=1)
    return s, folder, out


@pytest.mark.slow
def test_tiny_suite_runs_scores_and_reruns_to_the_same_hash(tiny_results, tmp_path):
    s, folder, res = tiny_results
    d = res["pid"]
    assert len(d["rows"]) == 2 * (1 + 2)                  # calm once, light turbulence x 2 seeds
    assert d["suite_sha256"] == s.sha256
    assert {r["outcome"] for r in d["rows"]} <= {"survived", "lost"}
    eff = [c for c in d["cells"] if c["fault"] == "elevator-effectiveness"]
    assert all(c["survival"] == 1.0 and c["post_fault.e1_rms_deg"] > 0 for c in eff)
    again = B.run_benchmark(s, "quick", "pid", tmp_path / "again", jobs=1)   # flown again
    assert again["run"]["flown_now"] == len(again["rows"])
    assert again["result_sha256"] == d["result_sha256"]
    same = B.run_benchmark(s, "quick", "pid", folder / "pid", jobs=1)        # from the store
    assert same["run"]["flown_now"] == 0 and same["result_sha256"] == d["result_sha256"]


@pytest.mark.slow
def test_cli_run_report_compare(tiny_results, tmp_path, capsys):
    from ftcbed.cli.main import main
    s, folder, res = tiny_results
    assert main(["benchmark", "report", str(folder / "pid"), str(folder / "proposed"),
                 "--out", str(tmp_path / "rep"), "--style", "paper"]) == 0
    for name in ("leaderboard.md", "scorecard.csv", "benchmark_survival.png",
                 "benchmark_recovery_cdf.png", "benchmark.html"):
        assert (tmp_path / "rep" / name).stat().st_size > 0
    lb = (tmp_path / "rep" / "leaderboard.md").read_text()
    assert res["pid"]["result_sha256"][:16] in lb
    capsys.readouterr()
    assert main(["benchmark", "compare", str(folder / "pid"), str(folder / "proposed"),
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["n_pairs"] == 6
    assert main(["benchmark", "show", "no-such-suite"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such suite" in err
    assert main(["benchmark", "report", str(tmp_path), "--out", str(tmp_path / "x")]) == 2


@pytest.mark.parametrize("sig, code", [("SIGINT", 130), ("SIGTERM", 143)])
def test_a_stopped_run_writes_no_result(tmp_path, monkeypatch, capsys, sig, code):
    """Before: a stopped run wrote benchmark.json ('score n/a; 6 failed' and a
    result_sha256, as a result would) and exited 130 for SIGTERM too."""
    import os
    import signal

    from ftcbed.cli.main import main
    real = B.fly_runs

    def fly_runs(*a, **kw):         # the signal comes before the first flight ends
        os.kill(os.getpid(), getattr(signal, sig))
        return real(*a, **kw)
    monkeypatch.setattr(B, "fly_runs", fly_runs)
    out = tmp_path / "res"
    assert main(["benchmark", "run", str(tiny_suite(tmp_path)), "--controller", "pid",
                 "--out", str(out)]) == code
    assert not (out / B.RESULT_FILE).exists()
    err = [ln for ln in capsys.readouterr().err.splitlines() if "ftcbed:" in ln]
    assert len(err) == 1 and err[0].startswith(f"ftcbed: interrupted ({sig}): ")
    assert "no benchmark.json written" in err[0]


def test_v1_cases_fly_the_envelope_v1_was_defined_with(tmp_path):
    """ftc-uav-v1 was defined with no load-factor limit. Its builder pins that for the
    locked file's hash (S.PINNED_BASE), so a per-aircraft default limit (the c172x's
    category) cannot change a v1 case; the file, and so the suite's hash, is unchanged."""
    import yaml

    from ftcbed.scenario.schema import load_scenario
    s = S.load_suite("ftc-uav-v1")
    assert s.sha256 == S.locked_hashes()["ftc-uav-v1"] == \
        "5577ccc2d023c4defe03b296aad8431d204e220e8fc9d73dda399bc4d62ba6ca"
    (case,) = [c for c in S.cases(s, "quick") if c.id ==
               "c172x/elevator-runaway/moderate/t20/calm/truth"]
    p = tmp_path / "case.yaml"
    p.write_text(yaml.safe_dump(case.scenario, sort_keys=False))
    env = load_scenario(p).envelope.resolved("c172x")
    assert (env.load_factor_max, env.load_factor_min) == (None, None)
    # without the pin the same case gets the aircraft's default limit: the pin is what holds
    unpinned = dict(case.scenario)
    unpinned.pop("envelope")
    p.write_text(yaml.safe_dump(unpinned, sort_keys=False))
    assert load_scenario(p).envelope.resolved("c172x").load_factor_max is not None
    assert S.describe(s)["pinned_by_builder"] == {"envelope": {"load_factor_limits": False}}


def test_load_factor_limits_false_contradicting_a_limit_is_refused():
    from ftcbed.scenario.schema import EnvelopeSpec
    with pytest.raises(ValueError, match="^load_factor_limits: false"):
        EnvelopeSpec(load_factor_limits=False, load_factor_max=3.8)
