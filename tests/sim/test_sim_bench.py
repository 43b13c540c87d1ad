"""Smoke test: bench/sim.py --quick runs and ends with the JSON line of DESIGN section 11."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench" / "sim.py"


@pytest.mark.timeout(60)
def test_quick_run_prints_the_figures_as_json() -> None:
    out = subprocess.run([sys.executable, str(BENCH), "--quick", "--seconds", "0.5", "--drift-seconds", "1"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    last = json.loads(out.stdout.strip().splitlines()[-1])
    assert last["bench"] == "sim" and isinstance(last["cpus"], int) and last["python"].count(".") == 2
    figures = {f["name"]: f for f in last["figures"]}
    assert set(figures) == {"realtime_factor", "realtime_drift_pct"}
    factor, drift = figures["realtime_factor"], figures["realtime_drift_pct"]
    assert factor["ours"] > 1 and factor["baseline"] > 1
    assert (factor["baseline_name"], factor["unit"], factor["better"]) == ("pybullet alone", "x", "higher")
    assert drift["baseline"] is None and drift["baseline_name"] is None
    assert (drift["unit"], drift["better"]) == ("%", "lower")
    assert drift["ours"] >= 0  # a smoke test: the shape, not the measurement
