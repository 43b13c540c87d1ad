"""Helpers the client tests share over a server's skill runtimes (tests share one server)."""

from __future__ import annotations

import asyncio

from opcua_skills.server.skill import SkillRuntime
from opcua_skills.statemachine import Command, State


async def back_to_idle(rt: SkillRuntime, timeout: float = 5.0) -> None:
    """Reset ``rt`` whenever it is in a final state until it is Idle; AssertionError naming the
    state it is stuck in after ``timeout`` seconds."""
    try:
        async with asyncio.timeout(timeout):
            while rt.state is not State.IDLE:
                if rt.state.is_final:
                    await rt.command(Command.RESET)
                await asyncio.sleep(0.02)
    except TimeoutError:
        raise AssertionError(f"{rt.name} stuck in {rt.state}") from None
