"""Smoke test of bench/bt_tick.py --quick: the JSON shape, never the speed."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "bench" / "bt_tick.py"


def test_bench_bt_tick_quick_prints_the_json_figures_last() -> None:
    out = subprocess.run(
        [sys.executable, str(BENCH), "--quick"], capture_output=True, text=True, timeout=60, check=True
    )
    lines = out.stdout.strip().splitlines()
    assert len(lines) > 1, "a human table comes before the JSON line"
    result = json.loads(lines[-1])
    assert result["bench"] == "bt_tick"
    assert isinstance(result["python"], str) and isinstance(result["cpus"], int)
    names = [f["name"] for f in result["figures"]]
    assert names == ["sequence100_us", "parallel100_us", "skills10_us"]
    for f in result["figures"]:
        assert set(f) == {"name", "ours", "baseline", "baseline_name", "unit", "better"}
        assert f["ours"] > 0 and f["unit"] == "us" and f["better"] == "lower"
        assert f["baseline_name"] == "py_trees"
        assert f["baseline"] is None or f["baseline"] > 0
