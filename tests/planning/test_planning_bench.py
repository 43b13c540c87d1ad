"""Smoke test of bench/plan.py --quick: it runs and its last line is the JSON of DESIGN 11
(speed is never asserted here)."""

from __future__ import annotations

from typing import Any

import pytest


@pytest.mark.timeout(120)
def test_bench_plan_quick_prints_a_table_and_the_json_figures_last(bench_quick: Any) -> None:
    run = bench_quick("plan.py", timeout=110)
    lines = run.stdout.strip().splitlines()
    assert any(line.split()[:1] == ["1000"] for line in lines[:-1])  # the human table
    assert [f["name"] for f in run.result["figures"]] == ["plan_ms_10", "plan_ms_100", "plan_ms_1000"]
    for f in run.result["figures"]:
        assert isinstance(f["ours"], float) and f["ours"] > 0
        assert f["baseline"] is None and f["unit"] == "ms" and f["better"] == "lower"
