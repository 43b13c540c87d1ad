"""Operator panel (HMI) driver: asks an operator for a value and returns it as a skill result.

Skill ``GetAxisPosition(Prompt, Timeout)`` -> ``Position``: shows ``Prompt`` in the state
(``Request``, ``Waiting = True``, ``TargetProvided = False``) and waits until an operator
answers - from any OPC UA client by writing the writable state variable ``Entry`` and calling
the device method ``Confirm()``, or by ``ConfirmPosition(Position)`` in one call, or from Python
with ``await driver.confirm(value)``. The value is checked against ``Entry``'s spec (type, min/max) in
the device file (out of range: ``MethodRefused(..., "BadOutOfRange")``, the request keeps
waiting). On confirmation ``Position`` and ``TargetProvided`` are set and the skill returns the
value. ``Cancel()`` makes it fail; ``Timeout > 0`` (clock seconds) fails it when nobody answers;
halting it (cancelling the task) withdraws the request. ``Clear()`` resets
``TargetProvided`` (the postcondition, predicate ``axis.target_set``), so the next
GetAxisPosition asks again.

Clock: the one given (a ``SimClock`` in a simulated cell, so Timeout is simulated time), or a
WallClock. There is no physics behind this device.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Mapping
from typing import Any, ClassVar

from ..model import DeviceSpec, OutOfRange, TypeMismatch
from .base import DeviceState, Driver, MethodRefused, SkillClock, SkillContext, SkillFailure

__all__ = ["DRIVER", "OperatorPanel"]


class OperatorPanel(Driver):
    """The driver behind ``devices/hmi.yaml`` (see the module docstring)."""

    requires: ClassVar[Mapping[str, str]] = {"Request": "String", "Waiting": "Boolean", "Entry": "Double", "Position": "Double",
                "TargetProvided": "Boolean"}

    def __init__(self, spec: DeviceSpec, state: DeviceState, clock: SkillClock | None = None) -> None:
        super().__init__(spec, state, clock)
        self._answer: asyncio.Future[float] | None = None

    @property
    def waiting(self) -> bool:
        return self._answer is not None and not self._answer.done()

    async def confirm(self, value: float | None = None) -> None:
        """Answer the waiting request with ``value`` (default: the state's ``Entry``); device method ``Confirm``.

        The answer is ``Entry``'s: a value its spec refuses (type, range) is refused with that reason."""
        if not self.waiting:
            raise MethodRefused("no request is waiting for the operator", "BadInvalidState")
        try:
            self.state.set("Entry", self.state["Entry"] if value is None else value)
        except TypeMismatch as exc:
            raise MethodRefused(str(exc), "BadTypeMismatch") from None
        except OutOfRange as exc:
            raise MethodRefused(str(exc), "BadOutOfRange") from None
        assert self._answer is not None
        self._answer.set_result(float(self.state["Entry"]))

    async def confirm_position(self, Position: float) -> None:  # noqa: N803 - the OPC UA input name
        """Device method ``ConfirmPosition(Position)``."""
        await self.confirm(Position)

    async def cancel(self) -> None:
        """Device method ``Cancel``: decline the waiting request."""
        if not self.waiting:
            raise MethodRefused("no request is waiting for the operator", "BadInvalidState")
        assert self._answer is not None
        self._answer.set_exception(SkillFailure("the operator declined the request"))

    async def clear(self) -> None:
        """Device method ``Clear``: forget the last answer (TargetProvided = False)."""
        self.state.set("TargetProvided", False)

    async def get_axis_position(self, ctx: SkillContext) -> dict[str, Any]:
        """GetAxisPosition(Prompt, Timeout) -> Position."""
        if self.waiting:
            raise SkillFailure("another request is already waiting for the operator")
        prompt = str(ctx.params.get("Prompt") or "Enter the axis target position")
        timeout = float(ctx.params.get("Timeout", 0.0) or 0.0)
        answer: asyncio.Future[float] = asyncio.get_running_loop().create_future()
        self._answer = answer
        self.state.update({"Request": prompt, "Waiting": True, "TargetProvided": False})
        try:
            if timeout > 0:
                timer: asyncio.Future[Any] = asyncio.ensure_future(ctx.sleep(timeout))
                try:
                    await asyncio.wait({answer, timer}, return_when=asyncio.FIRST_COMPLETED)
                finally:
                    timer.cancel()
                    with contextlib.suppress(asyncio.CancelledError):
                        await timer
                if not answer.done():
                    raise SkillFailure(f"no answer from the operator within {timeout} s")
            value = await answer
        finally:
            self._answer = None
            if not answer.done():
                answer.cancel()
            self.state.update({"Request": "", "Waiting": False})
        self.state.update({"Position": value, "TargetProvided": True})
        return {"Position": value}


DRIVER = OperatorPanel
