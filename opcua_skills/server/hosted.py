"""What the parts of a device server need of their device: ``HostedDevice``.

Alarms (``alarms.py``), the journal's event history (``eventhistory.py``) and the Machinery
presentation (``machinery.py``) are built for one device and read it back; ``DeviceServer``
implements this Protocol, so that none of them imports ``device.py`` (which imports them).
"""

from __future__ import annotations

from collections.abc import Mapping
from datetime import datetime
from typing import Any, Protocol

from asyncua import ua

from ..codec import DeviceNodes
from ..model import DeviceSpec
from .host import ServerHost
from .journal import Journal
from .skill import SkillRuntime

__all__ = ["HostedDevice"]


class _Alarm(Protocol):
    @property
    def active(self) -> bool: ...


class _Alarms(Protocol):
    @property
    def alarms(self) -> Mapping[str, _Alarm]: ...


class HostedDevice(Protocol):
    """A device as its alarms, event history and Machinery presentation see it."""

    @property
    def name(self) -> str: ...
    @property
    def spec(self) -> DeviceSpec: ...
    @property
    def idx(self) -> int:
        """The device's namespace index."""
    @property
    def types_idx(self) -> int: ...
    @property
    def server(self) -> Any:
        """The asyncua ``Server`` it is published on."""
    @property
    def host(self) -> ServerHost: ...
    @property
    def nodes(self) -> DeviceNodes: ...
    @property
    def journal(self) -> Journal | None: ...
    @property
    def skills(self) -> Mapping[str, SkillRuntime]: ...
    @property
    def alarms(self) -> _Alarms: ...

    async def write_many(self, writes: list[tuple[ua.NodeId, ua.Variant]], now: datetime) -> None:
        """Publish values that changed since they were last written (server side)."""
