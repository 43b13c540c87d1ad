"""The examples/bt_*.py ladder runs (each is small and self-checking)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("bt_*.py"))


@pytest.mark.parametrize("example", EXAMPLES, ids=[e.stem for e in EXAMPLES])
def test_example_runs(example: Path) -> None:
    root = str(example.parents[1])
    env = {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run(
        [sys.executable, str(example)], capture_output=True, text=True, timeout=30, cwd=root, env=env
    )
    assert out.returncode == 0, out.stderr
    assert "SUCCESS" in out.stdout
