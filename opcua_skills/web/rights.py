"""Who may press what on the dashboard, from what the devices publish.

Anyone logged in may press the emergency stop (``STOP_METHOD``); an Operator releases and
acknowledges it (``OPERATOR_METHODS``), answers an operator panel (a device with ``Waiting``,
``Request``, ``Entry`` and ``Confirm``) and commands skills; every other device method (a fault
injection, a test switch) is an Engineer's.
"""

from __future__ import annotations

from ..client.browse import DeviceHandle
from ..security.roles import Role

__all__ = ["OPERATOR_METHODS", "PANEL_METHODS", "STOP_METHOD", "is_panel", "method_role"]

STOP_METHOD = "TriggerEmergencyStop"
OPERATOR_METHODS = ("ReleaseEmergencyStop", "AcknowledgeSafety")
PANEL_STATE = ("Waiting", "Request", "Entry")
PANEL_METHODS = ("Confirm", "Cancel")


def is_panel(device: DeviceHandle) -> bool:
    """An operator panel: it asks (Request, Waiting) and takes an answer (Entry + Confirm)."""
    return all(v in device.state for v in PANEL_STATE) and "Confirm" in device.methods


def method_role(device: DeviceHandle, method: str) -> Role:
    """The lowest role that may call ``device.method`` from the dashboard."""
    if method == STOP_METHOD:
        return Role.OBSERVER
    if method in OPERATOR_METHODS or (is_panel(device) and method in PANEL_METHODS):
        return Role.OPERATOR
    return Role.ENGINEER
