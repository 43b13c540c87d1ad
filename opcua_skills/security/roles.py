"""Roles and what each may do (README: Secure mode).

Observer browses, reads and subscribes; Operator also commands skills and calls device methods;
Engineer also writes parameters (a ParameterSet write, or Start with arguments) and device
configuration (writable state variables); Admin may do everything an Engineer may. Every role
includes the ones below it, so a permission names the lowest role that holds it.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Role", "Permission", "allows"]


class Role(IntEnum):
    """A user's role; a higher role holds every permission of the lower ones."""

    OBSERVER = 1
    OPERATOR = 2
    ENGINEER = 3
    ADMIN = 4

    @classmethod
    def parse(cls, text: str) -> Role:
        """``"operator"``, ``"Operator"`` or ``"OPERATOR"``; ValueError names the valid roles."""
        try:
            return cls[text.strip().upper()]
        except KeyError:
            raise ValueError(f"unknown role {text!r}: choose one of {', '.join(r.label for r in cls)}") from None

    @property
    def label(self) -> str:
        return self.name.capitalize()


class Permission(IntEnum):
    """An action on the wire; its value is the lowest role that may take it."""

    READ = Role.OBSERVER
    COMMAND = Role.OPERATOR
    WRITE_PARAMETER = Role.ENGINEER
    CONFIGURE = Role.ENGINEER
    ADMINISTER = Role.ADMIN


def allows(role: Role | None, permission: Permission) -> bool:
    """True when ``role`` holds ``permission``; no role (anonymous) holds nothing."""
    return role is not None and int(role) >= int(permission)
