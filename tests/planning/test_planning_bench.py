"""Smoke test of bench/plan.py --quick: it runs and its last line is the JSON of DESIGN 11
(speed is never asserted here)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench" / "plan.py"


@pytest.mark.timeout(120)
def test_bench_plan_quick_prints_a_table_and_the_json_figures_last() -> None:
    out = subprocess.run(
        [sys.executable, str(BENCH), "--quick"], capture_output=True, text=True, timeout=110, check=True
    ).stdout
    lines = out.strip().splitlines()
    assert any(line.split()[:1] == ["1000"] for line in lines[:-1])  # the human table
    doc = json.loads(lines[-1])
    assert doc["bench"] == "plan" and isinstance(doc["cpus"], int) and doc["python"].count(".") == 2
    assert [f["name"] for f in doc["figures"]] == ["plan_ms_10", "plan_ms_100", "plan_ms_1000"]
    for f in doc["figures"]:
        assert isinstance(f["ours"], float) and f["ours"] > 0
        assert f["baseline"] is None and f["baseline_name"] is None
        assert f["unit"] == "ms" and f["better"] == "lower"
