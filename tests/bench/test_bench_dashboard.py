"""Smoke test of bench/dashboard.py: ``--quick`` runs in headless Chromium and its last line has the DESIGN 11 shape."""

from __future__ import annotations

from typing import Any

import pytest


@pytest.mark.timeout(150)
def test_dashboard_quick_prints_figures_json(bench_quick: Any) -> None:
    run = bench_quick("dashboard.py", timeout=140)
    assert set(run.figures) == {"ui_update_p50_ms", "ui_update_p99_ms", "tree_render_ms", "picture_fps", "picture_idle_fps",
                                "picture_ms", "realtime_factor_watched", "render_fps", "render_idle_fps", "render_ms",
                                "render_cpu_ms", "render_cpu_share", "main_cpu_share_rendered",
                                "realtime_factor_rendered"}
    assert run.figures["picture_fps"]["ours"] > 0 and run.figures["realtime_factor_watched"]["baseline"] > 0
    assert run.figures["render_fps"]["ours"] > 0 and run.figures["render_cpu_ms"]["ours"] > 0
    for f in (run.figures["ui_update_p50_ms"], run.figures["ui_update_p99_ms"]):
        assert f["unit"] == "ms" and f["better"] == "lower" and f["baseline_name"] == "raw SSE delivery"
        assert 0 < f["ours"] < 10_000 and 0 < f["baseline"] <= f["ours"] + 1.0
    assert "shown in the DOM" in run.stdout
    assert 0 < run.figures["tree_render_ms"]["ours"] < run.figures["ui_update_p99_ms"]["ours"]
