"""Smoke test of bench/secure.py: ``--quick`` runs a secure and an open server side by side."""

from __future__ import annotations

from typing import Any


def test_secure_quick_prints_secure_call_ms(bench_quick: Any) -> None:
    run = bench_quick("secure.py")
    assert set(run.figures) == {"secure_call_ms"}
    call = run.figures["secure_call_ms"]
    assert call["unit"] == "ms" and call["ours"] > 0 and call["baseline"] > 0
    assert call["baseline_name"] == "the same call without security"
    assert "secure connect (channel, session, scrypt)" in run.stdout
