"""Smoke test of bench/skill_cycle.py: ``--quick`` runs and its last line has the DESIGN 11 shape."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "bench" / "skill_cycle.py"


def test_skill_cycle_quick_prints_figures_json() -> None:
    proc = subprocess.run([sys.executable, str(BENCH), "--quick"], cwd=ROOT, capture_output=True, text=True,
                          timeout=50)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) > 1, "a human table comes before the JSON line"
    result = json.loads(lines[-1])
    assert result["bench"] == "skill_cycle"
    assert isinstance(result["python"], str) and result["python"].count(".") == 2
    assert isinstance(result["cpus"], int) and result["cpus"] >= 1
    figures = {f["name"]: f for f in result["figures"]}
    assert set(figures) == {"skill_cycle_ms", "rss_mb_per_device"}
    for f in figures.values():
        assert set(f) == {"name", "ours", "baseline", "baseline_name", "unit", "better"}
        assert isinstance(f["ours"], int | float) and f["ours"] > 0
        assert f["better"] == "lower"
    cycle = figures["skill_cycle_ms"]
    assert cycle["unit"] == "ms" and cycle["baseline_name"] == "raw asyncua call"
    assert isinstance(cycle["baseline"], int | float) and cycle["baseline"] > 0
    rss = figures["rss_mb_per_device"]
    assert rss["unit"] == "MB" and rss["baseline"] is None
