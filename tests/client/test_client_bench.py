"""Smoke test of bench/remote.py --quick: it runs and its last line is the JSON of DESIGN 11."""

from __future__ import annotations

from typing import Any

import pytest


@pytest.mark.timeout(150)
def test_bench_remote_quick_prints_the_json_shape(bench_quick: Any) -> None:
    by_name = bench_quick("remote.py", timeout=140).figures
    for name in ("reaction_p50_ms", "reaction_p99_ms", "remote_start_ms", "remote_complete_ms",
                 "scale_tick_p99_ms_n1"):
        assert name in by_name
    for f in by_name.values():
        assert isinstance(f["ours"], int | float) and f["unit"] == "ms" and f["better"] == "lower"
    assert by_name["remote_start_ms"]["baseline"] is not None
    assert by_name["reaction_p50_ms"]["baseline"] is None
