"""What the benchmarks share: their last line (README: Benchmarks), one JSON object of named
figures with the table before it, and the measuring helpers (percentiles, resident memory).

Scripts in bench/ are run as ``python bench/<name>.py``, so this module imports as ``report``.
"""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path
from typing import Any


def figure(name: str, ours: float, unit: str, *, baseline: float | None = None,
           baseline_name: str | None = None, better: str = "lower", digits: int = 4) -> dict[str, Any]:
    """One figure, measured side by side with its baseline (None where none applies)."""
    return {"name": name, "ours": round(ours, digits),
            "baseline": None if baseline is None else round(baseline, digits),
            "baseline_name": baseline_name if baseline is not None else None, "unit": unit, "better": better}


def emit(bench: str, figures: list[dict[str, Any]]) -> None:
    """Print the JSON line; call it last."""
    print(json.dumps({"bench": bench, "python": platform.python_version(), "cpus": os.cpu_count(),
                      "figures": figures}))


#: what a ``--quick`` run adds to its table's first line
QUICK_NOTE = " (quick run: not a measurement)"


def machine() -> str:
    """``python 3.11.7, 2 cpus``: what the figures were measured on, for a table's first line."""
    return f"python {platform.python_version()}, {os.cpu_count()} cpus"


def finish(bench: str, figures: list[dict[str, Any]]) -> None:
    """The figures as a table, then the JSON line: the end of a benchmark."""
    print_figures(figures)
    emit(bench, figures)


def print_figures(figures: list[dict[str, Any]]) -> None:
    """The figures as a table (before ``emit``)."""
    width = max((len(f["name"]) for f in figures), default=6) + 2
    print(f"{'figure':<{width}} {'ours':>10} {'baseline':>10}  unit")
    for f in figures:
        base = "-" if f["baseline"] is None else f"{f['baseline']:.3f}"
        print(f"{f['name']:<{width}} {f['ours']:>10.3f} {base:>10}  {f['unit']}")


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
