"""Measuring helpers the benchmarks share: percentiles and a process's resident memory.

Scripts in bench/ are run as ``python bench/<name>.py``, so this module imports as ``measure``.
"""

from __future__ import annotations

from pathlib import Path


def pct(values: list[float], q: float) -> float:
    """The ``q``-th percentile of ``values`` (nearest rank); NaN for no values."""
    if not values:
        return float("nan")
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q / 100 * (len(ordered) - 1))))]


def rss_mb(pid: int | str = "self") -> float:
    """Resident memory of process ``pid`` (MB) from /proc; without /proc, this process's peak
    (``ru_maxrss``) for ``"self"`` and NaN for another."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    if pid != "self":
        return float("nan")
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
