"""Smoke test of bench/skill_cycle.py: ``--quick`` runs and its last line has the DESIGN 11 shape."""

from __future__ import annotations

from typing import Any


def test_skill_cycle_quick_prints_figures_json(bench_quick: Any) -> None:
    figures = bench_quick("skill_cycle.py").figures
    assert set(figures) == {"skill_cycle_ms", "skill_cycle_no_fsync_ms", "raw_call_ms", "server_cpu_ms_per_cycle",
                            "rss_mb_per_device"}
    assert all(f["ours"] > 0 and f["better"] == "lower" for f in figures.values())
    for name in ("skill_cycle_ms", "skill_cycle_no_fsync_ms", "server_cpu_ms_per_cycle"):
        f = figures[name]
        assert f["unit"] == "ms" and f["baseline_name"] == "asyncua floor" and f["baseline"] > 0
    assert figures["raw_call_ms"]["baseline"] is None
    rss = figures["rss_mb_per_device"]
    assert rss["unit"] == "MB" and rss["baseline"] is None
