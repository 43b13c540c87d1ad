"""Smoke test of bench/skill_cycle.py: ``--quick`` runs and its last line has the DESIGN 11 shape."""

from __future__ import annotations

from typing import Any


def test_skill_cycle_quick_prints_figures_json(bench_quick: Any) -> None:
    figures = bench_quick("skill_cycle.py").figures
    assert set(figures) == {"skill_cycle_ms", "rss_mb_per_device"}
    assert all(f["ours"] > 0 and f["better"] == "lower" for f in figures.values())
    cycle = figures["skill_cycle_ms"]
    assert cycle["unit"] == "ms" and cycle["baseline_name"] == "raw asyncua call" and cycle["baseline"] > 0
    rss = figures["rss_mb_per_device"]
    assert rss["unit"] == "MB" and rss["baseline"] is None
