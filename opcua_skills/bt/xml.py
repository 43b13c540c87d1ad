"""BehaviorTree.CPP v4 XML import and export through a node registry (Groot2 opens our files).

::

    <root BTCPP_format="4" main_tree_to_execute="MainTree">
      <BehaviorTree ID="MainTree">
        <Sequence>
          <MoveAbsolute name="move" Target="{goal}"/>
          <SubTree ID="Park" target="{home}"/>
        </Sequence>
      </BehaviorTree>
      <BehaviorTree ID="Park">...</BehaviorTree>
      <TreeNodesModel>
        <Action ID="MoveAbsolute"><input_port name="Target" type="double"/></Action>
      </TreeNodesModel>
    </root>

The builtin nodes are BehaviorTree.CPP 4's standard library under its names and ports
(``RetryUntilSuccessful num_attempts=``, ``Timeout msec=``, ``Parallel success_count=
failure_count=``, ``Script code=``, ``Switch3 variable= case_1=`` ...) plus our
``ExpressionCondition expression="..."``. Every node accepts the pre/post-condition attributes
``_skipIf _failureIf _successIf _while _onSuccess _onFailure _onHalted _post``. Register your own
node types with :meth:`NodeRegistry.register` and script enums with
:meth:`NodeRegistry.register_enums`. An unknown node type (with the nearest known names), an unknown
or missing required port, a bad attribute value, a script syntax error (with its column) or a
port type mismatch raises :class:`XMLTreeError` with the element's file and line; ``<include>``d
files are read relative to the including one.
"""

from __future__ import annotations

import difflib
import enum
import os
import xml.parsers.expat
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

from .actions import Script, ScriptCondition, SetBlackboard, Sleep, UnsetBlackboard, WasEntryUpdated
from .blackboard import Blackboard, InputPort, Port, is_key_reference
from .composites import (
    AsyncFallback,
    AsyncSequence,
    Fallback,
    IfThenElse,
    Parallel,
    ParallelAll,
    ReactiveFallback,
    ReactiveSequence,
    Sequence,
    SequenceWithMemory,
    Switch2,
    Switch3,
    Switch4,
    Switch5,
    Switch6,
    TryCatch,
    WhileDoElse,
)
from .core import Action, AlwaysFailure, AlwaysRunning, AlwaysSuccess, AsyncAction, ExpressionCondition, Node
from .decorators import (
    Delay,
    ForceFailure,
    ForceSuccess,
    Inverter,
    KeepRunningUntilFailure,
    LoopBool,
    LoopDouble,
    LoopInt,
    LoopString,
    Precondition,
    Repeat,
    Retry,
    RunOnce,
    SkipUnlessUpdated,
    Timeout,
    WaitValueUpdate,
)
from .errors import BTError, ScriptError, XMLTreeError
from .script import compile_script
from .subtree import SubTree

__all__ = [
    "BTCPP_BUILTINS",
    "NodeModel",
    "NodeRegistry",
    "XMLTreeError",
    "default_registry",
    "dump_models",
    "dump_xml",
    "load_xml",
]

_KINDS = ("Action", "Condition", "Control", "Decorator", "SubTree")

#: node types BehaviorTree.CPP/Groot2 know without a TreeNodesModel entry
BTCPP_BUILTINS = frozenset(
    {
        "Sequence", "SequenceWithMemory", "ReactiveSequence", "AsyncSequence",
        "Fallback", "ReactiveFallback", "AsyncFallback", "Parallel", "ParallelAll",
        "IfThenElse", "WhileDoElse", "Switch2", "Switch3", "Switch4", "Switch5", "Switch6", "TryCatch",
        "Inverter", "ForceSuccess", "ForceFailure", "KeepRunningUntilFailure", "RunOnce",
        "RetryUntilSuccessful", "Repeat", "Timeout", "Delay", "Precondition",
        "LoopInt", "LoopDouble", "LoopString", "LoopBool", "SkipUnlessUpdated", "WaitValueUpdate",
        "AlwaysSuccess", "AlwaysFailure", "Script", "ScriptCondition", "SetBlackboard",
        "UnsetBlackboard", "Sleep", "WasEntryUpdated", "SubTree",
    }
)

#: the pre/post-condition attributes every node accepts, as Node.set_conditions keywords
CONDITION_ATTRIBUTES = {
    "_failureIf": "failure_if",
    "_successIf": "success_if",
    "_skipIf": "skip_if",
    "_while": "while_",
    "_onSuccess": "on_success",
    "_onFailure": "on_failure",
    "_onHalted": "on_halted",
    "_post": "post",
}
_ATTRIBUTE_OF = {v: k for k, v in CONDITION_ATTRIBUTES.items()}


@dataclass
class _Element:
    tag: str
    attrs: dict[str, str]
    line: int
    file: str | None = None
    children: list[_Element] = field(default_factory=list)


@dataclass
class NodeModel:
    """How to build one node type from XML (``build(name, attrs, children) -> Node``), its
    ports, its model category and, for export, ``attributes(node) -> dict``."""

    id: str
    kind: str
    ports: tuple[Port, ...]
    build: Callable[[str | None, dict[str, str], list[Node]], Node]
    attributes: Callable[[Node], dict[str, Any]] | None = None
    node_class: type | None = None


def _ports_of(n: Node) -> dict[str, Any]:
    return dict(n.remap)


class NodeRegistry:
    """Node types by XML ID. ``NodeRegistry()`` has the builtins; add yours with ``register``."""

    def __init__(self, builtins: bool = True) -> None:
        self.models: dict[str, NodeModel] = {}
        self._by_class: dict[type, str] = {}
        #: names usable in scripts for integers (BehaviorTree.CPP registerScriptingEnums)
        self.enums: dict[str, int] = {}
        if builtins:
            _register_builtins(self)

    def register_enums(self, values: type[enum.Enum] | Mapping[str, int]) -> None:
        """Make enum names usable in scripts: an IntEnum (or Enum of ints) class, or a mapping."""
        items = values.items() if isinstance(values, Mapping) else ((m.name, m.value) for m in values)
        for name, value in items:
            self.enums[str(name)] = int(value)

    def register(
        self,
        name: str,
        factory: Callable[..., Node] | type[Node],
        ports: Iterable[Port] | None = None,
        kind: str | None = None,
    ) -> None:
        """Register node type ``name``. ``factory`` is a Node subclass (called as
        ``cls(name=..., remap=...)``; ports default to ``cls.ports``) or a callable
        ``factory(name, remap) -> Node``. Decorator/Control kinds also get the children:
        ``factory(name, remap, children)``."""
        cls = factory if isinstance(factory, type) and issubclass(factory, Node) else None
        if ports is None:
            ports = cls.ports if cls is not None else ()
        ports = tuple(ports)
        if kind is None:
            kind = cls.kind if cls is not None else "Action"
        if kind not in _KINDS:
            raise BTError(f"kind must be one of {', '.join(_KINDS)}, not {kind!r}")

        def build(nm: str | None, attrs: dict[str, str], children: list[Node]) -> Node:
            nm = nm if nm is not None else name
            make: Any = cls if cls is not None else factory
            if cls is not None:
                if kind == "Decorator":
                    if len(children) != 1:
                        raise BTError(f"{name} needs exactly one child")
                    node = make(children[0], name=nm, remap=attrs)
                elif kind == "Control":
                    node = make(nm, children, remap=attrs)
                else:
                    node = make(name=nm, remap=attrs)
            elif kind in ("Decorator", "Control"):
                node = make(nm, attrs, children)
            else:
                node = make(nm, attrs)
            if not isinstance(node, Node):
                raise BTError(f"the factory of {name} returned {node!r}, not a Node")
            return node

        self.models[name] = NodeModel(name, kind, ports, build, _ports_of, cls)
        if cls is not None:
            self._by_class[cls] = name

    def _builtin(
        self,
        name: str,
        cls: type[Node],
        build: Callable[[str | None, dict[str, str], list[Node]], Node],
        ports: tuple[Port, ...] = (),
        attributes: Callable[[Node], dict[str, Any]] | None = None,
    ) -> None:
        self.models[name] = NodeModel(name, cls.kind, ports, build, attributes, cls)
        self._by_class.setdefault(cls, name)

    def model_for(self, node: Node) -> NodeModel | None:
        xml_id = node.xml_id
        if xml_id is not None and xml_id in self.models:
            return self.models[xml_id]
        for klass in type(node).__mro__:
            nm = self._by_class.get(klass)
            if nm is not None:
                return self.models[nm]
        return None

    def __contains__(self, name: object) -> bool:
        return name in self.models


def _int(attrs: dict[str, str], key: str, default: int) -> int:
    v = attrs.get(key)
    if v is None:
        return default
    try:
        return int(v.strip(), 0)
    except ValueError:
        raise BTError(f"{key}={v!r} is not an integer") from None


def _one(children: list[Node], what: str) -> Node:
    if len(children) != 1:
        raise BTError(f"{what} needs exactly one child, found {len(children)}")
    return children[0]


def _bool(attrs: dict[str, str], key: str, default: bool) -> bool:
    v = attrs.get(key)
    if v is None:
        return default
    low = v.strip().lower()
    if low in ("true", "1"):
        return True
    if low in ("false", "0"):
        return False
    raise BTError(f"{key}={v!r} is not a boolean")


def _float(attrs: dict[str, str], key: str) -> float:
    try:
        return float(attrs[key])
    except ValueError:
        raise BTError(f"{key}={attrs[key]!r} is not a number") from None


def _count(attrs: dict[str, str], key: str) -> int | str:
    """A Retry/Repeat count: an integer, or ``{key}`` read from the blackboard at run time."""
    v = attrs.get(key, "-1").strip()
    return v if is_key_reference(v) else _int(attrs, key, -1)


def _millis(seconds: float) -> int | float:
    ms = seconds * 1000.0
    return int(ms) if ms == int(ms) else ms


Build = Callable[[str | None, dict[str, str], list[Node]], Node]


def _register_builtins(r: NodeRegistry) -> None:
    def control(cls: type[Any]) -> Build:
        return lambda nm, a, ch: cls(nm, ch)

    def control_ports(cls: type[Any]) -> Build:
        return lambda nm, a, ch: cls(nm, ch, remap=a)

    def leaf(cls: type[Any]) -> Build:
        return lambda nm, a, ch: cls(nm)

    def leaf_ports(cls: type[Any]) -> Build:
        return lambda nm, a, ch: cls(name=nm, remap=a)

    def scripted(cls: type[Any]) -> Build:
        return lambda nm, a, ch: cls(name=nm, remap=a, enums=r.enums)

    def deco(cls: type[Any]) -> Build:
        return lambda nm, a, ch: cls(_one(ch, cls.__name__), name=nm)

    def deco_ports(cls: type[Any]) -> Build:
        return lambda nm, a, ch: cls(_one(ch, cls.__name__), name=nm, remap=a)

    for ctl in (Sequence, SequenceWithMemory, ReactiveSequence, AsyncSequence, Fallback, ReactiveFallback,
                AsyncFallback, IfThenElse, WhileDoElse):
        r._builtin(ctl.__name__, ctl, control(ctl))
    r._builtin(
        "Parallel",
        Parallel,
        lambda nm, a, ch: Parallel(nm, ch, _int(a, "success_count", -1), _int(a, "failure_count", 1)),
        (InputPort("success_count", int, -1), InputPort("failure_count", int, 1)),
        lambda n: {"success_count": n.success_threshold, "failure_count": n.failure_threshold},  # type: ignore[attr-defined]
    )
    r._builtin(
        "ParallelAll",
        ParallelAll,
        lambda nm, a, ch: ParallelAll(nm, ch, _int(a, "max_failures", 1)),
        (InputPort("max_failures", int, 1, "FAILURE if at least this many children failed"),),
        lambda n: {"max_failures": n.max_failures},  # type: ignore[attr-defined]
    )
    def switch(cls: type[Any]) -> Build:
        return lambda nm, a, ch: cls(nm, ch, remap=a, enums=r.enums)

    for sw in (Switch2, Switch3, Switch4, Switch5, Switch6):
        r._builtin(sw.__name__, sw, switch(sw), sw.ports, _ports_of)
    r._builtin("TryCatch", TryCatch, control_ports(TryCatch), TryCatch.ports, _ports_of)
    for dec in (Inverter, ForceSuccess, ForceFailure, KeepRunningUntilFailure):
        r._builtin(dec.__name__, dec, deco(dec))
    r._builtin(
        "RunOnce",
        RunOnce,
        lambda nm, a, ch: RunOnce(_one(ch, "RunOnce"), nm, then_skip=_bool(a, "then_skip", True)),
        (InputPort("then_skip", bool, True, "after the first run: SKIPPED, or else its result"),),
        lambda n: {} if n.then_skip else {"then_skip": False},  # type: ignore[attr-defined]
    )
    r._builtin(
        "RetryUntilSuccessful",
        Retry,
        lambda nm, a, ch: Retry(_one(ch, "RetryUntilSuccessful"), _count(a, "num_attempts"), name=nm),
        (InputPort("num_attempts", int),),
        lambda n: {"num_attempts": n.n_key or n.n},  # type: ignore[attr-defined]
    )
    r._builtin(
        "Repeat",
        Repeat,
        lambda nm, a, ch: Repeat(_one(ch, "Repeat"), _count(a, "num_cycles"), name=nm),
        (InputPort("num_cycles", int),),
        lambda n: {"num_cycles": n.n_key or n.n},  # type: ignore[attr-defined]
    )
    r._builtin(
        "Timeout",
        Timeout,
        lambda nm, a, ch: Timeout(_one(ch, "Timeout"), _float(a, "msec") / 1000.0, name=nm),
        (InputPort("msec", float),),
        lambda n: {"msec": _millis(n.duration)},  # type: ignore[attr-defined]
    )
    r._builtin(
        "Delay",
        Delay,
        lambda nm, a, ch: Delay(_one(ch, "Delay"), _float(a, "delay_msec"), name=nm),
        (InputPort("delay_msec", float, description="milliseconds to wait before ticking the child"),),
        lambda n: {"delay_msec": _millis(n.delay_msec / 1000.0)},  # type: ignore[attr-defined]
    )
    r._builtin(
        "Precondition",
        Precondition,
        lambda nm, a, ch: Precondition(_one(ch, "Precondition"), name=nm, remap=a, enums=r.enums),
        Precondition.ports,
        _ports_of,
    )
    for dp in (LoopInt, LoopDouble, LoopString, LoopBool, SkipUnlessUpdated, WaitValueUpdate):
        r._builtin(dp.__name__, dp, deco_ports(dp), dp.ports, _ports_of)
    for lf in (AlwaysSuccess, AlwaysFailure, AlwaysRunning):
        r._builtin(lf.__name__, lf, leaf(lf))
    for sc in (Script, ScriptCondition):
        r._builtin(sc.__name__, sc, scripted(sc), sc.ports, _ports_of)
    for lp in (SetBlackboard, UnsetBlackboard, Sleep, WasEntryUpdated):
        r._builtin(lp.__name__, lp, leaf_ports(lp), lp.ports, _ports_of)
    r._builtin(
        "ExpressionCondition",
        ExpressionCondition,
        lambda nm, a, ch: ExpressionCondition(a["expression"], name=nm),
        (InputPort("expression", str, description="condition in the opcua-skills condition language"),),
        lambda n: {"expression": n.expression},  # type: ignore[attr-defined]
    )


def _asynchronous(n: Node) -> bool:
    """A child that can stay RUNNING by itself: a stateful action or an AsyncSequence."""
    return isinstance(n, Action | AsyncAction | AsyncSequence)


def default_registry() -> NodeRegistry:
    """A fresh registry with the builtin node types."""
    return NodeRegistry()


# -- parsing ----------------------------------------------------------------------------------
def _parse(text: str, file: str | None) -> _Element:
    parser = xml.parsers.expat.ParserCreate()
    stack: list[_Element] = []
    root: list[_Element] = []

    def start(tag: str, attrs: dict[str, str]) -> None:
        el = _Element(tag, dict(attrs), parser.CurrentLineNumber, file)
        if stack:
            stack[-1].children.append(el)
        else:
            root.append(el)
        stack.append(el)

    def end(tag: str) -> None:
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(text, True)
    except xml.parsers.expat.ExpatError as exc:
        raise XMLTreeError(
            f"malformed XML: {xml.parsers.expat.ErrorString(exc.code)}", file, exc.lineno
        ) from None
    if not root:
        raise XMLTreeError("empty document", file, 1)
    return root[0]


class _Loader:
    def __init__(self, doc: _Element, registry: NodeRegistry, file: str | None) -> None:
        self.registry = registry
        self.file = file
        self.lines: dict[int, tuple[str | None, int]] = {}
        self.trees: dict[str, _Element] = {}
        #: node types the documents' <TreeNodesModel> declare: ID -> the declaring element
        self.declared: dict[str, _Element] = {}
        self._read(doc, set())
        if not self.trees:
            raise self.error("no <BehaviorTree> in the document", doc)
        main = doc.attrs.get("main_tree_to_execute")
        if main is None:
            mine = [t for t, el in self.trees.items() if el.file == doc.file]
            if len(mine) > 1:
                raise self.error("several trees and no main_tree_to_execute", doc)
            main = mine[0] if mine else next(iter(self.trees))
        if main not in self.trees:
            raise self.error(f"main_tree_to_execute={main!r}: no such BehaviorTree", doc)
        self.main = main
        self.doc = doc

    def _read(self, doc: _Element, seen: set[str]) -> None:
        """Collect the trees and node models of ``doc`` and of the files it includes."""
        if doc.tag != "root":
            raise self.error(f"the document element must be <root>, not <{doc.tag}>", doc)
        fmt = doc.attrs.get("BTCPP_format", "4")
        if fmt != "4":
            raise self.error(f"BTCPP_format={fmt!r} is not supported (only 4)", doc)
        if doc.file is not None:
            seen.add(os.path.realpath(doc.file))
        for el in doc.children:
            if el.tag == "BehaviorTree":
                tid = el.attrs.get("ID")
                if not tid:
                    raise self.error("<BehaviorTree> needs an ID", el)
                if tid in self.trees:
                    first = self.trees[tid]
                    raise self.error(f"BehaviorTree {tid!r} is defined twice (first at {_where(first)})", el)
                self.trees[tid] = el
            elif el.tag == "TreeNodesModel":
                for m in el.children:
                    if m.tag in _KINDS and m.attrs.get("ID"):
                        self.declared.setdefault(m.attrs["ID"], m)
                    else:
                        raise self.error(f"<TreeNodesModel> holds <{m.tag}>; expected Action, Condition, "
                                         "Control, Decorator or SubTree with an ID", m)
            elif el.tag == "include":
                self._include(el, seen)
            else:
                raise self.error(f"unexpected <{el.tag}> under <root>", el)

    def _include(self, el: _Element, seen: set[str]) -> None:
        if "ros_pkg" in el.attrs:
            raise self.error("<include ros_pkg=...> is not supported; give a path relative to this file", el)
        path = el.attrs.get("path")
        if not path:
            raise self.error("<include> needs a path", el)
        base = os.path.dirname(el.file) if el.file is not None else os.getcwd()
        target = os.path.join(base, path)
        if os.path.realpath(target) in seen:
            return  # already loaded (an include cycle or a diamond)
        try:
            text = Path(target).read_text(encoding="utf-8")
        except OSError as exc:
            raise self.error(f"<include path={path!r}>: cannot read {target}: {exc.strerror}", el) from None
        self._read(_parse(text, target), seen)

    def error(self, message: str, el: _Element | None) -> XMLTreeError:
        if el is None:
            return XMLTreeError(message, self.file, None)
        return XMLTreeError(message, el.file, el.line)

    def unknown(self, tag: str, el: _Element) -> XMLTreeError:
        """An unknown node type: where it is declared, if anywhere, and the nearest known names."""
        decl = self.declared.get(tag)
        if decl is not None:
            return self.error(
                f"node type {tag!r} is declared in the TreeNodesModel ({_where(decl)}) but not registered "
                "here (a skill of a device that is not connected?)", el)
        near = difflib.get_close_matches(tag, [*self.registry.models, "SubTree"], n=3, cutoff=0.6)
        hint = f"; nearest known: {', '.join(near)}" if near else ""
        return self.error(f"unknown node type {tag!r} (not in the registry){hint}", el)

    def build_tree(self, tid: str, active: tuple[str, ...]) -> Node:
        el = self.trees[tid]
        if len(el.children) != 1:
            raise self.error(
                f"BehaviorTree {tid!r} must have exactly one root node, found {len(el.children)}", el
            )
        return self.build(el.children[0], active + (tid,))

    def build(self, el: _Element, active: tuple[str, ...]) -> Node:
        tag = el.tag
        attrs = dict(el.attrs)
        if tag == "SubTree":
            return self.build_subtree(el, attrs, active)
        if tag in ("Action", "Condition", "Control", "Decorator") and "ID" in attrs:
            tag = attrs.pop("ID")  # BehaviorTree.CPP v3 style <Action ID="X"/>
        model = self.registry.models.get(tag)
        if model is None:
            raise self.unknown(tag, el)
        name = attrs.pop("name", None)
        scripts = self.conditions(tag, attrs, el)
        declared = {p.name: p for p in model.ports}
        for key in attrs:
            if key not in declared and not key.startswith("_"):
                raise self.error(
                    f"{tag}: unknown port {key!r}; declared: {', '.join(sorted(declared)) or 'none'}", el
                )
        for p in model.ports:
            if p.required and p.name not in attrs:
                raise self.error(
                    f"{tag}{' ' + repr(name) if name else ''}: missing required port {p.name!r}", el
                )
        ports = {k: v for k, v in attrs.items() if not k.startswith("_")}
        children = [self.build(c, active) for c in el.children]
        if model.kind in ("Action", "Condition") and children:
            raise self.error(f"{tag} is a leaf ({model.kind}) and cannot have children", el)
        try:
            node = model.build(name, ports, children)
            if scripts:
                node.set_conditions(enums=self.registry.enums, **scripts)
        except ScriptError as exc:
            raise self.error(f"{tag}: {exc}", el) from None
        except (BTError, ValueError, KeyError) as exc:
            raise self.error(f"{tag}: {exc}", el) from None
        if isinstance(node, ReactiveSequence) and sum(map(_asynchronous, node.children)) > 1:
            raise self.error(f"{tag}: a ReactiveSequence cannot have more than one asynchronous child", el)
        node.xml_id = tag
        self.lines[id(node)] = (el.file, el.line)
        return node

    def conditions(self, tag: str, attrs: dict[str, str], el: _Element) -> dict[str, str]:
        """Take the pre/post-condition attributes out of ``attrs`` (as set_conditions keywords)."""
        scripts: dict[str, str] = {}
        for key in [k for k in attrs if k.startswith("_")]:
            kw = CONDITION_ATTRIBUTES.get(key)
            if kw is not None:
                scripts[kw] = text = attrs.pop(key)
                try:
                    compile_script(text, self.registry.enums)
                except ScriptError as exc:
                    raise self.error(f"{tag}: {key}: {exc}", el) from None
                continue
            near = [a for a in CONDITION_ATTRIBUTES if a.lower() == key.lower()]
            if near:
                raise self.error(f"{tag}: unknown attribute {key!r}; did you mean {near[0]!r}?", el)
        return scripts

    def build_subtree(self, el: _Element, attrs: dict[str, str], active: tuple[str, ...]) -> Node:
        tid = attrs.pop("ID", None)
        if not tid:
            raise self.error("<SubTree> needs an ID", el)
        if tid not in self.trees:
            raise self.error(f"SubTree {tid!r}: no such BehaviorTree", el)
        if tid in active:
            raise self.error(f"SubTree {tid!r} includes itself", el)
        if el.children:
            raise self.error("<SubTree> cannot have children", el)
        name = attrs.pop("name", None)
        auto = attrs.pop("_autoremap", "false").strip().lower() in ("true", "1")
        scripts = self.conditions("SubTree", attrs, el)
        remap = {k: v for k, v in attrs.items() if not k.startswith("_")}
        child = self.build_tree(tid, active)
        node = SubTree(child, tid, name, remap=remap, autoremap=auto)
        if scripts:
            try:
                node.set_conditions(enums=self.registry.enums, **scripts)
            except ScriptError as exc:
                raise self.error(f"SubTree {tid!r}: {exc}", el) from None
        self.lines[id(node)] = (el.file, el.line)
        return node


def _where(el: _Element) -> str:
    return f"{el.file}:{el.line}" if el.file is not None else f"line {el.line}"


def load_xml(
    source: str | os.PathLike[str],
    registry: NodeRegistry | None = None,
    blackboard: Blackboard | None = None,
) -> Node:
    """Load the main tree of a BehaviorTree.CPP v4 document (XML text or a file path) and build
    it (``setup(blackboard)``), so that port type mismatches are reported now, with the line.

    As Groot2 writes projects: ``<include path="..."/>`` (relative to the including file; each file
    once), ``main_tree_to_execute`` (default: the only tree of the top file), ``<TreeNodesModel>``
    (read: a node type it declares that is not registered is named as such)."""
    file: str | None = None
    if isinstance(source, os.PathLike) or not str(source).lstrip().startswith("<"):
        file = os.fspath(source)
        try:
            text = Path(file).read_text(encoding="utf-8")
        except OSError as exc:
            raise XMLTreeError(f"cannot read: {exc.strerror}", file) from None
    else:
        text = str(source)
    loader = _Loader(_parse(text, file), registry or NodeRegistry(), file)
    tree = loader.build_tree(loader.main, ())
    try:
        tree.setup(blackboard if blackboard is not None else Blackboard())
    except BTError as exc:
        bad = getattr(exc, "node", None)
        where = loader.lines.get(id(bad), (file, None)) if bad is not None else (file, None)
        raise XMLTreeError(str(exc), *where) from None
    return tree


# -- writing ----------------------------------------------------------------------------------
def _text(v: Any) -> str:
    if v is True:
        return "true"
    if v is False:
        return "false"
    return str(v)


_BT_TYPES = {float: "double", int: "int", bool: "bool", str: "std::string"}


def dump_xml(
    tree: Node,
    registry: NodeRegistry | None = None,
    main_tree_id: str = "MainTree",
    uids: Mapping[int, int] | None = None,
) -> str:
    """BehaviorTree.CPP v4 XML for ``tree``: the main tree, one <BehaviorTree> per SubTree ID,
    and a <TreeNodesModel> with the non-builtin node types and their ports (for Groot2).

    ``uids`` (``id(node)`` -> number) writes BehaviorTree.CPP's metadata instead, as its
    ``WriteTreeToXML(tree, add_metadata=true)``: every element has its ``_uid`` and each SubTree
    instance its own <BehaviorTree> with a ``_fullpath`` (what a .btlog file holds)."""
    reg = registry or NodeRegistry()
    trees: dict[str, list[str]] = {}
    tree_ids: dict[str, str] = {}
    order: list[str] = []
    models: dict[str, tuple[str, tuple[Port, ...]]] = {}

    def element(n: Node, depth: int, out: list[str], inst: str) -> None:
        pad = "  " * depth
        meta = {"_uid": str(uids[id(n)])} if uids is not None else {}
        if isinstance(n, SubTree):
            attrs = {"ID": n.tree_id}
            if n.name != n.tree_id:
                attrs["name"] = n.name
            attrs.update({k: _text(v) for k, v in n.remap.items()})
            if n.autoremap:
                attrs["_autoremap"] = "true"
            attrs.update({_ATTRIBUTE_OF[k]: v for k, v in n.conditions.items()})
            key = n.tree_id
            if uids is not None:
                key = f"{inst}/{n.name}::{meta['_uid']}" if inst else f"{n.name}::{meta['_uid']}"
                attrs["_fullpath"] = key
            attrs.update(meta)
            out.append(f"{pad}<SubTree{_attrs(attrs)}/>")
            if key not in trees:
                trees[key] = []
                body: list[str] = []
                element(n.child, 2, body, key)
                trees[key] = body
                tree_ids[key] = n.tree_id
                order.append(key)
            return
        model = reg.model_for(n)
        if model is not None:
            tag = model.id
            extra = model.attributes(n) if model.attributes is not None else {}
            if tag not in BTCPP_BUILTINS:
                models[tag] = (model.kind, model.ports)
        else:
            tag = type(n).__name__
            extra = dict(n.remap)
            models[tag] = (n.kind, type(n).ports)
        attrs = {}
        defaults = {tag, type(n).__name__}
        if isinstance(n, ExpressionCondition):
            defaults.add(n.expression)
        if n.name not in defaults:
            attrs["name"] = n.name
        attrs.update({k: _text(v) for k, v in extra.items()})
        attrs.update({_ATTRIBUTE_OF[k]: v for k, v in n.conditions.items()})
        attrs.update(meta)
        if not n.children:
            out.append(f"{pad}<{tag}{_attrs(attrs)}/>")
            return
        out.append(f"{pad}<{tag}{_attrs(attrs)}>")
        for c in n.children:
            element(c, depth + 1, out, inst)
        out.append(f"{pad}</{tag}>")

    main: list[str] = []
    element(tree, 2, main, "")
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<root BTCPP_format="4" main_tree_to_execute={quoteattr(main_tree_id)}>',
    ]
    path = ' _fullpath=""' if uids is not None else ""
    lines.append(f"  <BehaviorTree ID={quoteattr(main_tree_id)}{path}>")
    lines += main
    lines.append("  </BehaviorTree>")
    for key in order:
        path = f" _fullpath={quoteattr(key)}" if uids is not None else ""
        lines.append(f"  <BehaviorTree ID={quoteattr(tree_ids[key])}{path}>")
        lines += trees[key]
        lines.append("  </BehaviorTree>")
    lines += _model_lines(models)
    lines.append("</root>")
    return "\n".join(lines) + "\n"


def _model_lines(models: dict[str, tuple[str, tuple[Port, ...]]]) -> list[str]:
    lines = ["  <TreeNodesModel>"]
    for tag in sorted(models):
        kind, ports = models[tag]
        if not ports:
            lines.append(f"    <{kind} ID={quoteattr(tag)}/>")
            continue
        lines.append(f"    <{kind} ID={quoteattr(tag)}>")
        for p in ports:
            pa: dict[str, str] = {"name": p.name}
            t = _BT_TYPES.get(p.type)
            if t is not None:
                pa["type"] = t
            if p.default is not None and p.direction != "output" and not p.required:
                pa["default"] = _text(p.default)
            elem = {"input": "input_port", "output": "output_port", "inout": "inout_port"}[p.direction]
            if p.description:
                lines.append(f"      <{elem}{_attrs(pa)}>{_escape(p.description)}</{elem}>")
            else:
                lines.append(f"      <{elem}{_attrs(pa)}/>")
        lines.append(f"    </{kind}>")
    lines.append("  </TreeNodesModel>")
    return lines


def dump_models(registry: NodeRegistry) -> str:
    """A BehaviorTree.CPP v4 document holding only the ``<TreeNodesModel>`` of the registry's
    node types that BehaviorTree.CPP does not know (a module's remote skills and conditions with
    their ports, types and descriptions): Groot2 imports it as its palette."""
    models = {m.id: (m.kind, m.ports) for m in registry.models.values() if m.id not in BTCPP_BUILTINS}
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', '<root BTCPP_format="4">', *_model_lines(models), "</root>"]
    return "\n".join(lines) + "\n"


def _attrs(attrs: dict[str, str]) -> str:
    return "".join(f" {k}={quoteattr(v)}" for k, v in attrs.items())


def _escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
