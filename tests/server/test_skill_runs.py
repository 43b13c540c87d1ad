"""A skill's tree is built once and reset for every run: nothing of one run reaches the next."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path
from typing import Any

from asyncua import Client

from opcua_skills.drivers.base import DeviceState, SkillContext, SkillFailure, SkillFunction
from opcua_skills.drivers.testdouble import TestDoubleDriver
from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer
from opcua_skills.statemachine import Command, State

DEVICES = Path(__file__).resolve().parents[2] / "devices"


class LateDriver(TestDoubleDriver):
    """``Count``'s first run ignores its halt and fails late; later runs wait for ``release``."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.starts = 0
        self.late_end = asyncio.Event()
        self.release = asyncio.Event()

    def skill_function(self, skill: str) -> SkillFunction:
        async def run(ctx: SkillContext) -> dict[str, Any]:
            self.starts += 1
            if self.starts == 1:
                try:
                    await asyncio.sleep(3600)
                except asyncio.CancelledError:
                    await asyncio.sleep(0.3)  # past the halt timeout: the next run has begun
                    self.late_end.set()
                    raise SkillFailure("the first run, late") from None
            await self.release.wait()
            return {"Count": 2}

        return run


async def wait_state(skill: Any, state: State) -> None:
    async with asyncio.timeout(10):
        while skill.state is not state:
            await asyncio.sleep(0.005)


async def test_an_earlier_run_that_ends_late_leaves_the_next_runs_failure_reason_alone() -> None:
    spec = load_device(DEVICES / "station.yaml")
    spec.options["halt_timeout"] = 0.1
    driver = LateDriver(spec, DeviceState(spec))
    async with DeviceServer(spec, driver, journal=None) as dev:
        count = dev.skills["Count"]
        assert (await count.command(Command.START)).is_good()
        await wait_state(count, State.EXECUTE)
        assert (await count.command(Command.STOP)).is_good()
        await wait_state(count, State.STOPPED)
        assert "halt" in count.failure_reason  # the halt timed out; the first F_skill still runs
        assert (await count.command(Command.RESET)).is_good()
        await wait_state(count, State.IDLE)
        assert (await count.command(Command.START)).is_good()
        await wait_state(count, State.EXECUTE)
        await asyncio.wait_for(driver.late_end.wait(), 5)  # the first run fails while the second runs
        await asyncio.sleep(0.05)
        assert count.state is State.EXECUTE
        driver.set_error(True)  # the second run's invariant fails
        await wait_state(count, State.STOPPED)
        assert "NoError" in count.failure_reason, count.failure_reason
        assert "first run" not in count.failure_reason and "halt" not in count.failure_reason


async def test_a_skill_runs_again_after_it_completed_stopped_and_failed() -> None:
    spec = load_device(DEVICES / "station.yaml")
    async with DeviceServer(spec, journal=None) as dev:
        count, fail = dev.skills["Count"], dev.skills["Fail"]
        for _ in range(3):
            assert (await count.command(Command.START)).is_good()
            await wait_state(count, State.COMPLETED)
            assert (await count.command(Command.RESET)).is_good()
            assert (await fail.command(Command.START)).is_good()
            await wait_state(fail, State.STOPPED)
            assert fail.failure_reason == "Fail always fails"
            assert (await fail.command(Command.RESET)).is_good()
        assert dev.state["Counter"] == 6  # Count and Fail each ran three times


async def test_start_returns_with_the_skill_executing_and_its_f_skill_starting_on_the_next_loop_turn() -> None:
    spec = load_device(DEVICES / "station.yaml")
    driver = LateDriver(spec, DeviceState(spec))
    driver.starts = 1  # every run waits for release
    async with DeviceServer(spec, driver, journal=None) as dev:
        count = dev.skills["Count"]
        assert (await count.command(Command.START)).is_good()
        assert count.state is State.EXECUTE and driver.starts == 1
        await asyncio.sleep(0)
        assert driver.starts == 2  # F_skill runs
        driver.release.set()
        await wait_state(count, State.COMPLETED)


async def test_an_invariant_false_at_the_first_tick_stops_the_skill_after_start_returned() -> None:
    spec = load_device(DEVICES / "station.yaml")
    async with DeviceServer(spec, journal=None) as dev:
        dev.driver.set_error(True)  # type: ignore[attr-defined]
        count = dev.skills["Count"]
        assert (await count.command(Command.START)).is_good()  # no precondition: Start is accepted
        await wait_state(count, State.STOPPED)
        assert count.result == "Failure" and "NoError" in count.failure_reason
        assert dev.state["Counter"] == 0  # F_skill never ran


async def test_the_journal_names_a_user_only_for_commanded_transitions(tmp_path: Path) -> None:
    """The skill's own transitions run in the task the Start call made, in that call's context;
    they are StateComplete, not the caller's."""
    path = tmp_path / "journal.jsonl"
    async with DeviceServer(load_device(DEVICES / "station.yaml"), journal=path) as dev:
        nodes = dev.skills["Count"].nodes
        async with Client(dev.endpoint) as client:
            skill = client.get_node(nodes.root)
            await skill.call_method(nodes.methods["Start"])
            await wait_state(dev.skills["Count"], State.COMPLETED)
            await skill.call_method(nodes.methods["Reset"])
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    users = [(e["cause"], e.get("user")) for e in lines if e.get("skill") == "Count"]
    assert users == [("Start", "anonymous"), ("StateComplete", None), ("StateComplete", None),
                     ("StateComplete", None), ("Reset", "anonymous"), ("StateComplete", None)]
