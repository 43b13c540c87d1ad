"""Smoke test of bench/dashboard.py: ``--quick`` runs in headless Chromium and its last line has the DESIGN 11 shape."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "bench" / "dashboard.py"


@pytest.mark.timeout(60)
def test_dashboard_quick_prints_figures_json() -> None:
    proc = subprocess.run([sys.executable, str(BENCH), "--quick"], cwd=ROOT, capture_output=True, text=True,
                          timeout=50)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) > 1, "a human table comes before the JSON line"
    result = json.loads(lines[-1])
    assert result["bench"] == "dashboard"
    assert isinstance(result["cpus"], int) and result["cpus"] >= 1
    figures = {f["name"]: f for f in result["figures"]}
    assert set(figures) == {"ui_update_p50_ms", "ui_update_p99_ms"}
    for f in figures.values():
        assert set(f) == {"name", "ours", "baseline", "baseline_name", "unit", "better"}
        assert f["unit"] == "ms" and f["better"] == "lower" and f["baseline_name"] == "raw SSE delivery"
        assert 0 < f["ours"] < 10_000 and 0 < f["baseline"] <= f["ours"] + 1.0
    assert "shown in the DOM" in proc.stdout
