"""Where a device or orchestrator keeps what must survive a restart (DESIGN section 10).

One state directory per application name: the journal of skill transitions, the application
certificate and key, the trust folder and the user file of secure mode. ``state_dir`` picks it:
an explicit path wins, then ``$OPCUA_SKILLS_STATE_DIR/<name>``, then
``$XDG_STATE_HOME/opcua-skills/<name>``, then ``~/.local/state/opcua-skills/<name>``.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["state_dir"]


def state_dir(name: str, explicit: str | os.PathLike[str] | None = None, *, create: bool = True) -> Path:
    """The state directory of application ``name`` (created with mode 0700 unless ``create`` is false)."""
    if explicit is not None:
        path = Path(explicit)
    elif os.environ.get("OPCUA_SKILLS_STATE_DIR"):
        path = Path(os.environ["OPCUA_SKILLS_STATE_DIR"]) / name
    else:
        base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
        path = Path(base) / "opcua-skills" / name
    if create:
        path.mkdir(parents=True, exist_ok=True, mode=0o700)
    return path
