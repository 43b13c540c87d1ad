"""Smoke test of bench/scale.py: ``--quick`` serves generated cells (N = 1 and 3 devices of 10
skills, one and two processes), runs every skill, and its last line has the DESIGN 11 shape with
the figures of issue 19 (named for N = 3 in the quick run, N = 100 in the full one)."""

from __future__ import annotations

from typing import Any

import pytest


@pytest.mark.timeout(200)
@pytest.mark.exclusive  # its last phase runs two busy loops
def test_scale_quick_prints_figures_json_and_loses_no_device(bench_quick: Any) -> None:
    run = bench_quick("scale.py", timeout=190)
    figures = run.figures
    assert set(figures) == {"scale_rss_mb_per_device_n3", "scale_start_s_n3", "scale_tick_p99_ms_n3",
                            "scale_reaction_p99_ms_n3", "scale_false_losses", "scale_tick_p99_ms_10_running_n3",
                            "scale_server_mb_per_device"}
    assert all(f["better"] == "lower" for f in figures.values())
    for name in ("scale_start_s_n3", "scale_tick_p99_ms_n3", "scale_reaction_p99_ms_n3",
                 "scale_tick_p99_ms_10_running_n3"):
        f = figures[name]
        assert f["ours"] > 0 and f["baseline"] > 0 and f["baseline_name"].startswith("the N = 1 cell, same run"), f
    assert figures["scale_server_mb_per_device"]["baseline_name"] == "asyncua's own node store, same run"
    assert figures["scale_false_losses"]["ours"] == 0, run.stdout
    rows = [ln.split() for ln in run.stdout.splitlines() if ln.startswith("     3")]
    assert [r[1:3] for r in rows] == [["1", "1"], ["2", "2"]], run.stdout  # one connection per server
