"""The benchmark's HTML page in headless Chromium (Debian's chromium): every table and
figure is in the DOM after its scripts ran, every figure decoded, and the console holds
no error. Without Chromium the test skips saying so; with FTCBED_REQUIRE_CHROMIUM=1
(.ci/run) it fails instead."""
from __future__ import annotations

import os
import re

import pytest

from benchmark_fixtures import tiny_suite
from ftcbed.benchmark import browser, report
from ftcbed.benchmark import score as B
from ftcbed.benchmark import suite as S


def _need_chromium():
    if browser.find_chromium() is None:
        msg = ("no Chromium found (Debian: apt-get install chromium chromium-driver): "
               "the benchmark page is not checked")
        if os.environ.get("FTCBED_REQUIRE_CHROMIUM") == "1":
            pytest.fail(msg)
        pytest.skip(msg)


def _results(tmp_path):
    """Two laws' results on the tiny suite's cases, with made-up outcomes (no flight)."""
    s = S.load_suite(str(tiny_suite(tmp_path)))
    docs = []
    for k, law in enumerate(("lawA", "lawB")):
        rows = []
        for c in S.cases(s, "quick"):
            for seed in c.seeds:
                status = ("completed", "stall", "timeout")[(seed + k + len(rows)) % 3]
                rows.append({"case": c.id, "airframe": c.airframe, "fault": c.fault,
                             "severity": c.severity, "onset_s": c.onset_s, "wind": c.wind,
                             "sensors": c.sensors, "deterministic": c.deterministic,
                             "seed": seed, "run_id": f"{k}{seed}", "status": status,
                             "outcome": B.outcome(status), "exit_time_s": 24.0,
                             **{m: 0.3 + 0.1 * seed + k for m in B.SCORED}})
        docs.append(B.result_document(s, "quick", law, rows))
    return docs


@pytest.mark.slow
def test_page_has_every_table_and_figure_and_no_console_error(tmp_path):
    _need_chromium()
    docs = _results(tmp_path)
    paths = report.write_report(docs, tmp_path / "rep")
    dom, console = browser.dump_dom(paths["benchmark.html"])
    assert console == [], console
    n_cells = sum(len(d["cells"]) for d in docs)
    for table_id, n_rows in (("leaderboard", len(docs)), ("scorecard", n_cells)):
        m = re.search(rf'<table[^>]*id="{table_id}".*?<tbody>(.*?)</tbody>', dom, re.S)
        assert m, f"table {table_id} missing from the DOM"
        assert m.group(1).count("<tr>") == n_rows
    for stem in report.FIGURES:
        m = re.search(rf"<figure id=\"fig-{stem}\">\s*<img ([^>]*)>", dom)
        assert m, f"figure {stem} missing from the DOM"
        assert 'data-decoded="yes"' in m.group(1), f"figure {stem} did not decode"
    assert "http://" not in dom.split("<body", 1)[1] and "https://" not in dom  # offline


@pytest.mark.slow
def test_screenshot_is_a_png_of_the_page(tmp_path):
    _need_chromium()
    paths = report.write_report(_results(tmp_path), tmp_path / "rep")
    png = browser.screenshot(paths["benchmark.html"], tmp_path / "shot.png", 800, 600)
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    import struct
    assert struct.unpack(">II", data[16:24]) == (800, 600)
