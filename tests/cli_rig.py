"""The command line in a subprocess, for tests: one command to its end (``cli``), or ``cell up``
running while a test uses its servers (``cell_up``). Both run this checkout's package."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def cli(*args: str, cwd: Path, timeout: float = 90) -> subprocess.CompletedProcess[str]:
    """``python -m opcua_skills ARGS`` in ``cwd``, its output captured, no stdin."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "opcua_skills", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)


@contextmanager
def cell_up(cell: Path, name: str, cwd: Path, *options: str, wait_s: float = 90) -> Iterator[Path]:
    """``cell up CELL --free-ports OPTIONS`` in ``cwd`` (state in ``cwd/state``); yields the
    endpoints file ``cwd/<name>.endpoints`` once it exists (AssertionError if ``cell up`` exits or
    writes none within ``wait_s``). On leaving: SIGINT; unless the block raised, asserts that
    ``cell up`` exited 0 without a traceback."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OPCUA_SKILLS_STATE_DIR": str(cwd / "state")}
    proc = subprocess.Popen([sys.executable, "-m", "opcua_skills", "cell", "up", str(cell), "--free-ports", *options],
                            cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    file = cwd / f"{name}.endpoints"
    try:
        deadline = time.monotonic() + wait_s
        while not file.exists():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, f"cell up wrote no endpoints file within {wait_s} s"
            time.sleep(0.1)
        yield file
    finally:
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
