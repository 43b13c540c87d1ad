"""Device behaviour: the driver contract and the drivers that ship with opcua-skills."""

from .base import (
    Clock,
    DeviceState,
    Driver,
    MethodRefused,
    SkillContext,
    SkillFailure,
    WallClock,
    load_driver,
)

__all__ = ["Clock", "DeviceState", "Driver", "MethodRefused", "SkillContext", "SkillFailure", "WallClock", "load_driver"]
