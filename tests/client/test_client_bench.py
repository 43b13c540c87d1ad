"""Smoke test of bench/remote.py --quick: it runs and its last line is the JSON of DESIGN 11."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench" / "remote.py"


@pytest.mark.timeout(150)
def test_bench_remote_quick_prints_the_json_shape() -> None:
    proc = subprocess.run([sys.executable, str(BENCH), "--quick"], capture_output=True, text=True, timeout=140)
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = json.loads(proc.stdout.strip().splitlines()[-1])
    assert data["bench"] == "remote" and isinstance(data["cpus"], int) and data["python"]
    names = [f["name"] for f in data["figures"]]
    for name in ("reaction_p50_ms", "reaction_p99_ms", "remote_start_ms", "remote_complete_ms",
                 "scale_tick_p99_ms_n1"):
        assert name in names
    for f in data["figures"]:
        assert set(f) == {"name", "ours", "baseline", "baseline_name", "unit", "better"}
        assert isinstance(f["ours"], int | float) and f["unit"] == "ms" and f["better"] == "lower"
    by_name = {f["name"]: f for f in data["figures"]}
    assert by_name["remote_start_ms"]["baseline"] is not None
    assert by_name["reaction_p50_ms"]["baseline"] is None
