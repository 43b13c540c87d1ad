"""Smoke test of bench/load.py: ``--quick`` runs the cell with a few load clients, fails no skill,
and its last line has the DESIGN 11 shape with the figures of issue 7."""

from __future__ import annotations

from typing import Any

import pytest


@pytest.mark.timeout(150)
def test_load_quick_prints_figures_json_and_fails_no_skill(bench_quick: Any) -> None:
    run = bench_quick("load.py", timeout=140)
    figures = run.figures
    assert set(figures) == {"load_tick_p99_ms", "load_failed_skills", "secure_call_ms"}
    assert all(f["better"] == "lower" for f in figures.values())
    tick = figures["load_tick_p99_ms"]
    assert tick["unit"] == "ms" and tick["ours"] > 0 and tick["baseline"] > 0
    assert tick["baseline_name"] == "same run without the load clients"
    failed = figures["load_failed_skills"]
    assert failed["ours"] == 0 and failed["baseline"] is None, run.stdout
    assert "monitored items" in run.stdout and "journal cost per transition" in run.stdout
