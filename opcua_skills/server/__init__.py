"""The device side: asyncua servers publishing skills (docs/wire-contract.md)."""

from ..contract import TYPES_URI
from .device import DeviceServer
from .host import ServerHost, free_port
from .skill import SkillRuntime

__all__ = ["DeviceServer", "ServerHost", "SkillRuntime", "TYPES_URI", "free_port"]
