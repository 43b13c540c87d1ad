"""The harmonized skill state machine (docs/wire-contract.md): pure, table-driven, no I/O.

ISA-88/PackML states with their MTP codes, nested in the OPC UA Part 10 program states;
commands with their MTP codes; the command table and the automatic ("state complete")
transitions. ``SkillStateMachine`` holds one current state and refuses what the table refuses.
"""

from __future__ import annotations

import enum
import functools
from dataclasses import dataclass

__all__ = [
    "FINAL_STATES",
    "Command",
    "IllegalTransition",
    "Part10",
    "SkillStateMachine",
    "State",
    "Transition",
    "command_enable",
    "next_state",
]


class State(enum.IntEnum):
    """Harmonized states; the value is the MTP state code (StateCur)."""

    STOPPED = 4
    STARTING = 8
    IDLE = 16
    RESETTING = 32768
    EXECUTE = 64
    STOPPING = 128
    ABORTING = 256
    ABORTED = 512
    HOLDING = 1024
    HELD = 2048
    UNHOLDING = 4096
    COMPLETING = 65536
    COMPLETED = 131072

    @property
    def label(self) -> str:
        """The state's browse name, e.g. ``Execute``."""
        return _STATE_LABELS[self]

    @property
    def part10(self) -> Part10:
        return PART10_OF[self]

    @property
    def is_final(self) -> bool:
        """A state a run ends in: Completed, Stopped or Aborted."""
        return self in FINAL_STATES

    @property
    def is_active(self) -> bool:
        """Running or Suspended in Part 10 terms: the skill is doing something."""
        return PART10_OF[self] in (Part10.RUNNING, Part10.SUSPENDED)


#: the states a run ends in; a Reset leaves them
FINAL_STATES = frozenset({State.COMPLETED, State.STOPPED, State.ABORTED})


class Part10(enum.Enum):
    """OPC UA Part 10 program states; the value is the ProgramStateMachineType state's NodeId."""

    READY = 2400
    RUNNING = 2402
    SUSPENDED = 2404
    HALTED = 2406

    @property
    def label(self) -> str:
        return _PART10_LABELS[self]

    @property
    def number(self) -> int:
        """The Part 10 state number (Halted 11, Ready 12, Running 13, Suspended 14)."""
        return {Part10.HALTED: 11, Part10.READY: 12, Part10.RUNNING: 13, Part10.SUSPENDED: 14}[self]


class Command(enum.IntEnum):
    """Skill commands; the value is the MTP command code (CommandOp, CommandEn bit)."""

    RESET = 2
    START = 4
    STOP = 8
    HOLD = 16
    UNHOLD = 32
    ABORT = 256

    @property
    def label(self) -> str:
        return _COMMAND_LABELS[self]


# one table per enum: State and Command are both IntEnums whose values overlap (STARTING == STOP == 8)
_STATE_LABELS = {m: m.name.capitalize() for m in State}
_PART10_LABELS = {m: m.name.capitalize() for m in Part10}
_COMMAND_LABELS = {m: m.name.capitalize() for m in Command}

PART10_OF: dict[State, Part10] = {
    State.IDLE: Part10.READY,
    State.STARTING: Part10.RUNNING,
    State.EXECUTE: Part10.RUNNING,
    State.COMPLETING: Part10.RUNNING,
    State.HOLDING: Part10.RUNNING,
    State.UNHOLDING: Part10.RUNNING,
    State.STOPPING: Part10.RUNNING,
    State.ABORTING: Part10.RUNNING,
    State.HELD: Part10.SUSPENDED,
    State.COMPLETED: Part10.HALTED,
    State.STOPPED: Part10.HALTED,
    State.ABORTED: Part10.HALTED,
    State.RESETTING: Part10.HALTED,
}

#: Part 10 method names and the command each maps to.
METHOD_COMMANDS: dict[str, Command] = {
    "Start": Command.START,
    "Halt": Command.STOP,
    "Suspend": Command.HOLD,
    "Resume": Command.UNHOLD,
    "Reset": Command.RESET,
    "Abort": Command.ABORT,
}

_STOPPABLE = (State.STARTING, State.EXECUTE, State.COMPLETING, State.HOLDING, State.HELD, State.UNHOLDING)

#: (state, command) -> next state. Everything absent is refused.
COMMAND_TABLE: dict[tuple[State, Command], State] = {
    (State.IDLE, Command.START): State.STARTING,
    (State.EXECUTE, Command.HOLD): State.HOLDING,
    (State.HELD, Command.UNHOLD): State.UNHOLDING,
    **{(s, Command.STOP): State.STOPPING for s in _STOPPABLE},
    **{(s, Command.ABORT): State.ABORTING for s in State if s not in (State.ABORTING, State.ABORTED)},
    **{(s, Command.RESET): State.RESETTING for s in (State.COMPLETED, State.STOPPED, State.ABORTED)},
}

#: Automatic transitions, taken when the acting state's work is done ("state complete").
STATE_COMPLETE: dict[State, State] = {
    State.STARTING: State.EXECUTE,
    State.EXECUTE: State.COMPLETING,
    State.COMPLETING: State.COMPLETED,
    State.HOLDING: State.HELD,
    State.UNHOLDING: State.EXECUTE,
    State.STOPPING: State.STOPPED,
    State.ABORTING: State.ABORTED,
    State.RESETTING: State.IDLE,
}

#: The skill's own BT failed while executing: Execute (or Starting/Unholding) -> Stopping.
FAIL_TABLE: dict[State, State] = {
    State.STARTING: State.STOPPING,
    State.EXECUTE: State.STOPPING,
    State.UNHOLDING: State.STOPPING,
    State.COMPLETING: State.STOPPING,
}


class IllegalTransition(Exception):
    """A command or event that the table does not allow in the current state."""

    def __init__(self, state: State, what: str) -> None:
        self.state = state
        self.what = what
        super().__init__(f"{what} is not allowed in state {state.label}")


@dataclass(frozen=True, slots=True)
class Transition:
    """One state change: ``cause`` is the command's label, or ``StateComplete``/``Fail``."""

    source: State
    target: State
    cause: str

    @property
    def name(self) -> str:
        """Transition browse name, e.g. ``IdleToStarting``."""
        return _transition_names(self.source, self.target)[0]

    @property
    def part10_name(self) -> str | None:
        """The Part 10 transition (e.g. ``ReadyToRunning``), None if the Part 10 state holds."""
        return _transition_names(self.source, self.target)[1]


@functools.cache
def _transition_names(source: State, target: State) -> tuple[str, str | None]:
    """A transition's browse name and its Part 10 transition's (None if the Part 10 state holds)."""
    a, b = source.part10, target.part10
    return f"{source.label}To{target.label}", None if a is b else f"{a.label}To{b.label}"


def next_state(state: State, command: Command) -> State | None:
    """The state a command leads to, or None if the command is not allowed."""
    return COMMAND_TABLE.get((state, command))


def command_enable(state: State) -> int:
    """The CommandEn bitmask: the OR of the codes of every command allowed in ``state``."""
    return _COMMAND_EN[state]


_COMMAND_EN: dict[State, int] = {
    s: sum(int(c) for c in Command if (s, c) in COMMAND_TABLE) for s in State
}


class SkillStateMachine:
    """One skill's current harmonized state; every change goes through the tables."""

    __slots__ = ("state",)

    def __init__(self, state: State = State.IDLE) -> None:
        self.state = state

    def allows(self, command: Command) -> bool:
        return (self.state, command) in COMMAND_TABLE

    def command(self, command: Command) -> Transition:
        """Apply a command; raises IllegalTransition and changes nothing if not allowed."""
        target = COMMAND_TABLE.get((self.state, command))
        if target is None:
            raise IllegalTransition(self.state, f"command {command.label}")
        return self._move(target, command.label)

    def complete(self) -> Transition:
        """The acting state's work is done: take its automatic transition."""
        target = STATE_COMPLETE.get(self.state)
        if target is None:
            raise IllegalTransition(self.state, "StateComplete")
        return self._move(target, "StateComplete")

    def fail(self) -> Transition:
        """The skill's BT failed: go to Stopping."""
        target = FAIL_TABLE.get(self.state)
        if target is None:
            raise IllegalTransition(self.state, "Fail")
        return self._move(target, "Fail")

    @property
    def command_enable(self) -> int:
        return _COMMAND_EN[self.state]

    def _move(self, target: State, cause: str) -> Transition:
        transition = Transition(self.state, target, cause)
        self.state = target
        return transition
