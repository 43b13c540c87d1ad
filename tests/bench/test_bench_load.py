"""Smoke test of bench/load.py: ``--quick`` runs the cell with a few load clients, fails no skill,
and its last line has the DESIGN 11 shape with the figures of issue 7."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "bench" / "load.py"


@pytest.mark.timeout(150)
def test_load_quick_prints_figures_json_and_fails_no_skill() -> None:
    proc = subprocess.run([sys.executable, str(BENCH), "--quick"], cwd=ROOT, capture_output=True, text=True,
                          timeout=140, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.strip().splitlines()
    assert len(lines) > 1, "a human table comes before the JSON line"
    result = json.loads(lines[-1])
    assert result["bench"] == "load"
    assert isinstance(result["cpus"], int) and result["cpus"] >= 1
    figures = {f["name"]: f for f in result["figures"]}
    assert {"load_tick_p99_ms", "load_failed_skills"} <= set(figures) <= {
        "load_tick_p99_ms", "load_failed_skills", "secure_call_ms"}
    for f in figures.values():
        assert set(f) == {"name", "ours", "baseline", "baseline_name", "unit", "better"}
        assert f["better"] == "lower"
    tick = figures["load_tick_p99_ms"]
    assert tick["unit"] == "ms" and tick["ours"] > 0 and tick["baseline"] > 0
    assert tick["baseline_name"] == "same run without the load clients"
    failed = figures["load_failed_skills"]
    assert failed["ours"] == 0 and failed["baseline"] is None, proc.stdout
    assert "monitored items" in proc.stdout and "journal cost per transition" in proc.stdout
