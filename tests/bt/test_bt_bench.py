"""Smoke test of bench/bt_tick.py --quick: the JSON shape, never the speed."""

from __future__ import annotations

from typing import Any


def test_bench_bt_tick_quick_prints_the_json_figures_last(bench_quick: Any) -> None:
    result = bench_quick("bt_tick.py", timeout=60).result
    assert [f["name"] for f in result["figures"]] == ["sequence100_us", "parallel100_us", "skills10_us", "scripted10_us"]
    for f in result["figures"]:
        assert f["ours"] > 0 and f["unit"] == "us" and f["better"] == "lower"
        assert f["baseline_name"] == "py_trees" and f["baseline"] > 0
