"""The behavior-tree engine: pure Python, no OPC UA (DESIGN section 6).

Leaves (:class:`Action`, :class:`SyncAction`, :class:`AsyncAction`, :class:`Condition`,
:class:`ExpressionCondition`), composites (three sequences, two fallbacks, Parallel),
decorators, SubTree, :func:`skill_bt`, a typed blackboard with ports, the :class:`Runner`,
traces, rendering and BehaviorTree.CPP v4 XML.
"""

from .blackboard import MISSING, Blackboard, InOutPort, InputPort, OutputPort, Port
from .clock import WALL_CLOCK, Clock, ManualClock, WallClock
from .composites import (
    Composite,
    Fallback,
    Parallel,
    ReactiveFallback,
    ReactiveSequence,
    Selector,
    Sequence,
    SequenceWithMemory,
)
from .core import (
    Action,
    AlwaysFailure,
    AlwaysRunning,
    AlwaysSuccess,
    AsyncAction,
    Condition,
    ExpressionCondition,
    Node,
    Status,
    SyncAction,
)
from .decorators import (
    Decorator,
    ForceFailure,
    ForceSuccess,
    Inverter,
    KeepRunningUntilFailure,
    Repeat,
    Retry,
    RunOnce,
    Timeout,
)
from .errors import BlackboardError, BTError, XMLTreeError
from .render import render_dot, render_text, snapshot
from .runner import Runner
from .skill import skill_bt
from .subtree import SubTree
from .trace import TraceRecorder, replay
from .xml import NodeRegistry, dump_xml, load_xml

__all__ = [
    "MISSING",
    "WALL_CLOCK",
    "Action",
    "AlwaysFailure",
    "AlwaysRunning",
    "AlwaysSuccess",
    "AsyncAction",
    "BTError",
    "Blackboard",
    "BlackboardError",
    "Clock",
    "Composite",
    "Condition",
    "Decorator",
    "ExpressionCondition",
    "Fallback",
    "ForceFailure",
    "ForceSuccess",
    "InOutPort",
    "InputPort",
    "Inverter",
    "KeepRunningUntilFailure",
    "ManualClock",
    "Node",
    "NodeRegistry",
    "OutputPort",
    "Parallel",
    "Port",
    "ReactiveFallback",
    "ReactiveSequence",
    "Repeat",
    "Retry",
    "RunOnce",
    "Runner",
    "Selector",
    "Sequence",
    "SequenceWithMemory",
    "Status",
    "SubTree",
    "SyncAction",
    "Timeout",
    "TraceRecorder",
    "WallClock",
    "XMLTreeError",
    "dump_xml",
    "load_xml",
    "render_dot",
    "render_text",
    "replay",
    "skill_bt",
    "snapshot",
]
