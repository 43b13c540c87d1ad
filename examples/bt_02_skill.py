#!/usr/bin/env python3
"""bt_02: the paper's Skill_BT with an asynchronous action, ticked by the Runner.

Fallback(C_post, SequenceWithMemory(C_pre, ReactiveSequence(C_inv, F_skill))): the axis moves
towards Target; an injected error (the invariant NoError turning false) halts the motion and
the skill fails; after clearing the error the next activation checks the precondition again.
"""

from __future__ import annotations

import asyncio

from opcua_skills.bt import AsyncAction, Blackboard, ExpressionCondition, Status, skill_bt
from opcua_skills.bt.render import render_text
from opcua_skills.bt.runner import Runner


def build(bb: Blackboard) -> tuple[Runner, AsyncAction]:
    async def move() -> None:
        while abs(bb["Position"] - bb["Target"]) > 1e-9:
            step = max(-0.1, min(0.1, bb["Target"] - bb["Position"]))
            bb.set("Position", round(bb["Position"] + step, 6))
            await asyncio.sleep(0.01)

    action = AsyncAction(move, name="Move")
    tree = skill_bt(
        pre=[ExpressionCondition("Target >= 0", name="TargetSet")],
        inv=[ExpressionCondition("not Error", name="NoError")],
        post=[ExpressionCondition("abs(Position - Target) <= 0.001", name="AtTarget")],
        action=action,
        name="MoveAbsolute",
    )
    return Runner(tree, period=0.05, blackboard=bb), action


async def main() -> None:
    bb = Blackboard({"Position": 0.0, "Target": 0.5, "Error": False})
    runner, _ = build(bb)
    print("run 1:", await runner.run_until_done(timeout=5))
    print(render_text(runner.tree), end="")

    bb.set("Target", 1.0)
    asyncio.get_running_loop().call_later(0.03, bb.set, "Error", True)
    status = await runner.run_until_done(timeout=5)
    print("run 2:", status, "--", runner.tree.failure_reason, "at", bb["Position"])
    print(render_text(runner.tree), end="")

    bb.set("Error", False)
    print("run 3:", await runner.run_until_done(timeout=5), "at", bb["Position"])
    assert status is Status.FAILURE


if __name__ == "__main__":
    asyncio.run(main())
