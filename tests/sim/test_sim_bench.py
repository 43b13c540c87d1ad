"""Smoke test: bench/sim.py --quick runs and ends with the JSON line of DESIGN section 11."""

from __future__ import annotations

from typing import Any

import pytest


@pytest.mark.timeout(60)
def test_quick_run_prints_the_figures_as_json(bench_quick: Any) -> None:
    figures = bench_quick("sim.py", "--seconds", "0.5", "--drift-seconds", "1", timeout=60).figures
    assert set(figures) == {"realtime_factor", "realtime_drift_pct"}
    factor, drift = figures["realtime_factor"], figures["realtime_drift_pct"]
    assert factor["ours"] > 1 and factor["baseline"] > 1
    assert (factor["baseline_name"], factor["unit"], factor["better"]) == ("pybullet alone", "x", "higher")
    assert drift["baseline"] is None
    assert (drift["unit"], drift["better"]) == ("%", "lower")
    assert drift["ours"] >= 0  # a smoke test: the shape, not the measurement
