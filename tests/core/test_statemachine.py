"""Every (state, command) pair of the harmonized state machine, against DESIGN section 4."""

from __future__ import annotations

import pytest

from opcua_skills.statemachine import (
    COMMAND_TABLE,
    Command,
    IllegalTransition,
    Part10,
    SkillStateMachine,
    State,
    command_enable,
)

S, C = State, Command
ACTIVE = (S.STARTING, S.EXECUTE, S.COMPLETING, S.HOLDING, S.HELD, S.UNHOLDING)

#: the table as DESIGN section 4 writes it, spelled out independently of the module
EXPECTED: dict[tuple[State, Command], State] = {
    (S.IDLE, C.START): S.STARTING,
    (S.EXECUTE, C.HOLD): S.HOLDING,
    (S.HELD, C.UNHOLD): S.UNHOLDING,
    **{(s, C.STOP): S.STOPPING for s in ACTIVE},
    **{(s, C.ABORT): S.ABORTING for s in State if s not in (S.ABORTING, S.ABORTED)},
    **{(s, C.RESET): S.RESETTING for s in (S.COMPLETED, S.STOPPED, S.ABORTED)},
}


@pytest.mark.parametrize("state", list(State), ids=lambda s: s.label)
@pytest.mark.parametrize("command", list(Command), ids=lambda c: c.label)
def test_every_state_command_pair(state: State, command: Command) -> None:
    sm = SkillStateMachine(state)
    if (state, command) in EXPECTED:
        t = sm.command(command)
        assert (t.source, t.target, sm.state) == (state, EXPECTED[(state, command)], EXPECTED[(state, command)])
    else:
        with pytest.raises(IllegalTransition):
            sm.command(command)
        assert sm.state is state  # refused: no change


def test_table_matches_design_exactly() -> None:
    assert COMMAND_TABLE == EXPECTED


def test_mtp_codes() -> None:
    assert {s.label: int(s) for s in State} == {
        "Stopped": 4, "Starting": 8, "Idle": 16, "Resetting": 32768, "Execute": 64, "Stopping": 128,
        "Aborting": 256, "Aborted": 512, "Holding": 1024, "Held": 2048, "Unholding": 4096,
        "Completing": 65536, "Completed": 131072,
    }  # fmt: skip
    assert {c.label: int(c) for c in Command} == {"Reset": 2, "Start": 4, "Stop": 8, "Hold": 16, "Unhold": 32, "Abort": 256}


def test_part10_nesting() -> None:
    assert S.IDLE.part10 is Part10.READY
    assert {s for s in State if s.part10 is Part10.RUNNING} == {
        S.STARTING, S.EXECUTE, S.COMPLETING, S.HOLDING, S.UNHOLDING, S.STOPPING, S.ABORTING}
    assert {s for s in State if s.part10 is Part10.SUSPENDED} == {S.HELD}
    assert {s for s in State if s.part10 is Part10.HALTED} == {S.COMPLETED, S.STOPPED, S.ABORTED, S.RESETTING}


@pytest.mark.parametrize("state", list(State), ids=lambda s: s.label)
def test_command_enable_is_the_allowed_commands(state: State) -> None:
    assert command_enable(state) == sum(int(c) for c in Command if (state, c) in EXPECTED)


def test_happy_path_and_automatic_transitions() -> None:
    sm = SkillStateMachine()
    path = [sm.command(C.START), sm.complete(), sm.complete(), sm.complete(), sm.command(C.RESET), sm.complete()]
    assert [t.name for t in path] == [
        "IdleToStarting", "StartingToExecute", "ExecuteToCompleting", "CompletingToCompleted",
        "CompletedToResetting", "ResettingToIdle"]
    assert [t.part10_name for t in path] == ["ReadyToRunning", None, None, "RunningToHalted", None, "HaltedToReady"]


def test_hold_unhold_stop_and_fail() -> None:
    sm = SkillStateMachine(S.EXECUTE)
    assert sm.command(C.HOLD).target is S.HOLDING
    assert sm.complete().target is S.HELD
    assert sm.command(C.UNHOLD).target is S.UNHOLDING
    assert sm.complete().target is S.EXECUTE
    assert sm.fail().target is S.STOPPING
    assert sm.complete().target is S.STOPPED


@pytest.mark.parametrize("state", [S.IDLE, S.HELD, S.COMPLETED, S.STOPPED, S.ABORTED], ids=lambda s: s.label)
def test_resting_states_have_no_automatic_transition(state: State) -> None:
    sm = SkillStateMachine(state)
    with pytest.raises(IllegalTransition):
        sm.complete()
    assert sm.state is state
