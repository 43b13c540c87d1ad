"""SimClock: simulated time, accelerated and real-time stepping, sleepers, callbacks."""

from __future__ import annotations

import asyncio
import math
import time

import pytest

from opcua_skills.sim import CONTROL, PHYSICS, SAMPLE, SimClock, SimWorld, parse_speed

DT = 1.0 / 240.0


async def test_sleep_counts_simulated_steps() -> None:
    clock = SimClock(speed=math.inf)
    async with clock:
        start = clock.steps
        await clock.sleep(1.0)
        assert clock.steps - start == 240
        assert clock.now() == pytest.approx(start * DT + 1.0)


async def test_accelerated_is_much_faster_than_real_time() -> None:
    world = SimWorld(DT)
    world.load_urdf("kuka_iiwa/model.urdf", useFixedBase=True)
    clock = SimClock(speed=math.inf)
    remove = world.attach(clock)
    try:
        async with clock:
            t0 = time.perf_counter()
            await clock.sleep(10.0)
            wall = time.perf_counter() - t0
    finally:
        remove()
        world.close()
    assert world.step_count >= 2400
    assert 10.0 / wall > 10, f"only {10.0 / wall:.1f}x real time"


async def test_real_time_does_not_drift() -> None:
    clock = SimClock(speed=1.0)
    async with clock:
        await clock.sleep(DT)  # aligned with the stepping task
        t0, s0 = time.perf_counter(), clock.now()
        for _ in range(10):  # many short sleeps must not add up their latencies
            await clock.sleep(0.1)
        wall, sim = time.perf_counter() - t0, clock.now() - s0
        assert abs(clock.lag()) < 0.05  # on schedule
    assert sim == pytest.approx(1.0, abs=1e-9)
    assert abs(wall - sim) / sim < 0.05, f"{sim} s simulated took {wall} s"


async def test_speed_factor_runs_that_many_times_real_time() -> None:
    clock = SimClock(speed=4.0)
    async with clock:
        await clock.sleep(DT)
        t0 = time.perf_counter()
        await clock.sleep(2.0)
        wall = time.perf_counter() - t0
    assert wall == pytest.approx(0.5, abs=0.1)


@pytest.mark.parametrize("speed", [math.inf, 2.0])
async def test_sleepers_wake_exactly_at_their_deadlines(speed: float) -> None:
    clock = SimClock(speed=speed)
    woke: dict[float, float] = {}

    async def sleeper(seconds: float) -> None:
        start = clock.now()
        await clock.sleep(seconds)
        woke[seconds] = clock.now() - start

    async with clock:
        await asyncio.gather(*(sleeper(s) for s in (0.5, 0.1, 0.3, DT, 0.25, 0.01)))
    for seconds, slept in woke.items():
        expected = math.ceil(seconds / DT - 1e-9) * DT  # whole steps
        assert slept == pytest.approx(expected, abs=1e-9), seconds
    assert len(woke) == 6


async def test_sleep_until_and_non_positive_sleep() -> None:
    clock = SimClock(speed=math.inf)
    async with clock:
        await clock.sleep_until(clock.now() + 0.5)
        t = clock.now()
        await clock.sleep(0)
        await clock.sleep(-1)
        await clock.sleep_until(t - 1)
        assert clock.now() - t < 0.2  # a few loop iterations of at most 8 steps


async def test_accelerated_stepping_yields_to_the_loop() -> None:
    """OPC UA shares the loop: a fast clock must not starve other tasks."""
    world = SimWorld(DT)
    world.load_urdf("kuka_iiwa/model.urdf", useFixedBase=True)
    clock = SimClock(speed=math.inf)
    remove = world.attach(clock)
    gaps: list[float] = []
    try:
        async with clock:
            last = time.perf_counter()
            for _ in range(200):
                await asyncio.sleep(0)
                now = time.perf_counter()
                gaps.append(now - last)
                last = now
    finally:
        remove()
        world.close()
    gaps.sort()
    assert gaps[len(gaps) // 2] < 0.003, f"median gap {gaps[len(gaps) // 2] * 1000:.2f} ms"
    assert gaps[-1] < 0.05


async def test_callbacks_run_in_order_and_can_be_removed() -> None:
    clock = SimClock(speed=math.inf)
    calls: list[str] = []
    clock.add_step_callback(lambda: calls.append("sample"), SAMPLE)
    clock.add_step_callback(lambda: calls.append("physics"), PHYSICS)
    remove = clock.add_step_callback(lambda: calls.append("control"), CONTROL)
    clock.step(2)
    assert calls == ["control", "physics", "sample"] * 2
    remove()
    remove()  # idempotent
    calls.clear()
    clock.step()
    assert calls == ["physics", "sample"]


async def test_a_failing_callback_is_removed_and_time_goes_on(caplog: pytest.LogCaptureFixture) -> None:
    clock = SimClock(speed=math.inf)
    count = 0

    def bad() -> None:
        nonlocal count
        count += 1
        raise RuntimeError("boom")

    clock.add_step_callback(bad)
    async with clock:
        await clock.sleep(0.1)
    assert count == 1
    assert clock.now() >= 0.1
    assert "boom" in caplog.text


async def test_wait_for_times_out_in_simulated_time() -> None:
    clock = SimClock(speed=math.inf)
    async with clock:
        t = clock.now()
        with pytest.raises(TimeoutError):
            await clock.wait_for(clock.sleep(10.0), 1.0)
        assert 1.0 <= clock.now() - t < 1.2  # the cancellation itself takes a loop iteration or two
        assert await clock.wait_for(asyncio.sleep(0, result=7), 1.0) == 7


async def test_sleepers_wait_while_stopped_and_cancel_cleanly() -> None:
    clock = SimClock(speed=math.inf)
    task = asyncio.ensure_future(clock.sleep(0.1))
    await asyncio.sleep(0.01)
    assert not task.done()  # not running: time stands still
    async with clock:
        await asyncio.wait_for(task, 1.0)
    cancelled = asyncio.ensure_future(clock.sleep(0.1))
    await asyncio.sleep(0)
    cancelled.cancel()
    async with clock:
        await clock.sleep(0.2)  # the cancelled sleeper is skipped
    assert cancelled.cancelled()


async def test_acquire_release_stops_only_what_it_started() -> None:
    clock = SimClock(speed=math.inf)
    clock.acquire()
    clock.acquire()
    assert clock.running
    await clock.release()
    assert clock.running
    await clock.release()
    assert not clock.running
    async with clock:  # started by its owner: users do not stop it
        clock.acquire()
        await clock.release()
        assert clock.running
    assert not clock.running


def test_speed_and_options() -> None:
    assert parse_speed("realtime") == 1.0
    assert parse_speed("max") == math.inf
    assert parse_speed("10x") == 10.0
    assert parse_speed(3) == 3.0
    for bad in ("slow", 0, -1, True, None):
        with pytest.raises(ValueError):
            parse_speed(bad)
    clock = SimClock.from_options({"speed": "max", "dt": 0.01})
    assert (clock.speed, clock.dt) == (math.inf, 0.01)
    with pytest.raises(ValueError):
        SimClock(dt=0)


async def test_real_time_catches_up_after_the_loop_was_blocked() -> None:
    clock = SimClock(speed=1.0)
    async with clock:
        await clock.sleep(0.05)
        time.sleep(0.2)  # somebody blocked the loop
        assert clock.lag() > 0.15
        await clock.sleep(0.3)
        assert abs(clock.lag()) < 0.05  # caught up, no drift left
