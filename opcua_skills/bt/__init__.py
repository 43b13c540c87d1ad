"""The behavior-tree engine: pure Python, no OPC UA (docs/bt.md).

Leaves (:class:`Action`, :class:`SyncAction`, :class:`AsyncAction`, :class:`Condition`,
:class:`ExpressionCondition`), BehaviorTree.CPP 4's standard node library (controls, decorators,
Script/ScriptCondition and the other standard leaves, the pre/post-condition scripts of every
node, SKIPPED), SubTree, :func:`skill_bt`, a typed blackboard with ports, the :class:`Runner`,
traces, rendering and BehaviorTree.CPP v4 XML. Extension contract: docs/bt.md.
"""

# actions, composites, core and decorators are re-exported whole (their ``__all__``), the
# other modules in part.
from . import actions, composites, core, decorators
from .actions import *  # noqa: F403
from .blackboard import MISSING, Blackboard, InOutPort, InputPort, OutputPort, Port
from .clock import WALL_CLOCK, Clock, ManualClock, WallClock
from .composites import *  # noqa: F403
from .core import *  # noqa: F403
from .decorators import *  # noqa: F403
from .errors import BlackboardError, BTError, ScriptError, XMLTreeError
from .render import render_dot, render_text, snapshot
from .runner import Runner
from .script import compile_script
from .skill import skill_bt
from .subtree import SubTree
from .trace import TraceRecorder, replay
from .xml import NodeRegistry, dump_xml, load_xml

__all__ = [
    "MISSING", "Blackboard", "InOutPort", "InputPort", "OutputPort", "Port",
    "WALL_CLOCK", "Clock", "ManualClock", "WallClock",
    "BTError", "BlackboardError", "ScriptError", "XMLTreeError",
    "render_dot", "render_text", "snapshot",
    "Runner",
    "compile_script",
    "skill_bt",
    "SubTree",
    "TraceRecorder", "replay",
    "NodeRegistry", "dump_xml", "load_xml",
]
__all__ += actions.__all__
__all__ += composites.__all__
__all__ += [name for name in core.__all__ if name not in __all__]  # core re-exports BTError
__all__ += decorators.__all__
__all__.sort()
