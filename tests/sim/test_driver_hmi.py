"""The operator panel: GetAxisPosition waits for the operator, Confirm completes it."""

from __future__ import annotations

import asyncio

import pytest
from sim_rig import Rig, rig

from opcua_skills.drivers.base import MethodRefused, SkillFailure


async def started(r: Rig, **params: object) -> asyncio.Future[dict[str, float]]:
    task = asyncio.ensure_future(r.run("GetAxisPosition", **params))
    await r.clock.sleep(0.1)
    return task


async def test_waits_until_the_operator_confirms() -> None:
    async with rig("hmi") as r:
        assert not r.holds("AxisTargetKnown")
        task = await started(r, Prompt="Where to?")
        await r.clock.sleep(5.0)
        assert not task.done()
        assert r.state["Waiting"] and r.state["Request"] == "Where to?" and r.holds("OperatorWaiting")
        await r.driver.confirm(0.42)
        assert await task == {"Position": 0.42}
        assert r.state["Position"] == 0.42 and not r.state["Waiting"] and r.state["Request"] == ""
        assert r.holds("AxisTargetKnown")
        assert r.spec.predicate("AxisTargetKnown") == "axis.target_set"


async def test_confirm_submits_the_written_entry() -> None:
    async with rig("hmi") as r:
        task = await started(r)
        r.state.set("Entry", 0.75)  # what a client's write to State/Entry does
        await r.driver.method_function("Confirm")()
        assert (await task)["Position"] == 0.75
        # and the one-call variant
        task = await started(r)
        await r.driver.method_function("ConfirmPosition")(Position=0.25)
        assert (await task)["Position"] == 0.25


async def test_out_of_range_confirm_is_refused_and_the_request_keeps_waiting() -> None:
    async with rig("hmi") as r:
        task = await started(r)
        for bad in (1.5, -0.1, float("nan")):
            with pytest.raises(MethodRefused) as refused:
                await r.driver.confirm(bad)
            assert refused.value.status == "BadOutOfRange"
        with pytest.raises(MethodRefused) as refused:
            await r.driver.confirm("0.5")  # type: ignore[arg-type]
        assert refused.value.status == "BadTypeMismatch"
        await r.clock.sleep(0.1)
        assert not task.done() and r.state["Waiting"]
        await r.driver.confirm(1.0)
        assert (await task)["Position"] == 1.0


async def test_confirm_without_a_request_is_refused() -> None:
    async with rig("hmi") as r:
        for call in (r.driver.confirm(0.5), r.driver.cancel()):
            with pytest.raises(MethodRefused) as refused:
                await call
            assert refused.value.status == "BadInvalidState"


async def test_cancel_timeout_halt_and_clear() -> None:
    async with rig("hmi") as r:
        task = await started(r)
        await r.driver.method_function("Cancel")()
        with pytest.raises(SkillFailure, match="declined"):
            await task
        assert not r.state["Waiting"]
        t0 = r.clock.now()
        with pytest.raises(SkillFailure, match="within 2.0 s"):
            await r.run("GetAxisPosition", Timeout=2.0)
        assert 2.0 <= r.clock.now() - t0 < 2.3
        task = await started(r)
        task.cancel()  # halting the skill withdraws the request
        with pytest.raises(asyncio.CancelledError):
            await task
        assert not r.state["Waiting"] and r.state["Request"] == ""
        task = await started(r)
        await r.driver.confirm(0.5)
        await task
        assert r.holds("AxisTargetKnown")
        await r.driver.method_function("Clear")()
        assert not r.holds("AxisTargetKnown")
