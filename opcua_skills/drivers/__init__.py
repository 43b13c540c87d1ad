"""Device behaviour: the driver contract and the drivers that ship with opcua-skills."""

from .base import (
    DeviceState,
    Driver,
    MethodRefused,
    SkillClock,
    SkillContext,
    SkillFailure,
    WallClock,
    load_driver,
)

__all__ = ["DeviceState", "Driver", "MethodRefused", "SkillClock", "SkillContext", "SkillFailure", "WallClock", "load_driver"]
