"""Our OPC UA type model (docs/wire-contract.md), built from code and exported as NodeSet2 XML.

``python -m opcua_skills.server.typemodel [PATH]`` (or ``opcua-skills nodeset``) regenerates
the committed ``nodesets/opcua-skills.NodeSet2.xml``; servers load that file with asyncua's XML
import at start (``load_type_model``) and never build type nodes one call at a time.
Every type node has a stable string NodeId in ``urn:opcua-skills:types``, e.g.
``ns=<idx>;s=SkillType.StateCur``.
"""

from __future__ import annotations

import asyncio
import functools
import sys
import tempfile
from pathlib import Path

from asyncua import Node, Server, ua
from asyncua.common.instantiate_util import instantiate

from ..contract import PART10_METHODS, REQUIRED_PROPERTY, TYPES_URI, UNSET_PROPERTY
from ..statemachine import COMMAND_TABLE, FAIL_TABLE, STATE_COMPLETE, State

__all__ = [
    "NODESET_PATH",
    "TYPES_URI",
    "generate_nodeset",
    "load_type_model",
    "state_node_id",
    "transition_node_id",
]

NODESET_PATH = Path(__file__).resolve().parent.parent / "nodesets" / "opcua-skills.NodeSet2.xml"

I = ua.ObjectIds  # noqa: E741
MANDATORY = ua.NodeId(I.ModellingRule_Mandatory)
EXEC_SM = "SkillExecutionStateMachineType"


@functools.cache  # one NodeId per state, shared by every skill of every device (nothing changes a NodeId)
def state_node_id(idx: int, state: State) -> ua.NodeId:
    """NodeId of a harmonized state's definition, the ExecutionState/CurrentState Id."""
    return ua.NodeId(f"{EXEC_SM}.{state.label}", idx)


@functools.cache
def transition_node_id(idx: int, source: State, target: State) -> ua.NodeId:
    return ua.NodeId(f"{EXEC_SM}.{source.label}To{target.label}", idx)


def harmonized_transitions() -> list[tuple[State, State]]:
    """Every (from, to) pair the state machine can take, in a stable order."""
    pairs = [(s, t) for (s, _command), t in COMMAND_TABLE.items()]
    pairs += [*STATE_COMPLETE.items(), *FAIL_TABLE.items()]
    return list(dict.fromkeys(pairs))


async def _mandatory(node: Node) -> Node:
    await node.set_modelling_rule(True)
    return node


async def _mandatory_tree(node: Node) -> None:
    """Mark a declaration's hierarchical children Mandatory, recursively (asyncua copies no rules)."""
    for child in await node.get_children(refs=ua.ObjectIds.HierarchicalReferences):
        if not await child.get_references(ua.ObjectIds.HasModellingRule):
            await child.set_modelling_rule(True)
        await _mandatory_tree(child)


async def _variable(parent: Node, nid: str, idx: int, name: str, value: object, vtype: ua.VariantType,
                    bname_ns: int | None = None, prop: bool = False) -> Node:
    qn = ua.QualifiedName(name, idx if bname_ns is None else bname_ns)
    add = parent.add_property if prop else parent.add_variable
    node = await add(ua.NodeId(nid, idx), qn, ua.Variant(value, vtype))
    return await _mandatory(node)


async def _build_exec_state_machine(server: Server, idx: int) -> Node:
    fsm = server.get_node(ua.NodeId(I.FiniteStateMachineType))
    smt = await fsm.add_object_type(ua.NodeId(EXEC_SM, idx), ua.QualifiedName(EXEC_SM, idx))
    cur, *_ = await instantiate(smt, server.get_node(ua.NodeId(I.FiniteStateVariableType)),
                               nodeid=ua.NodeId(f"{EXEC_SM}.CurrentState", idx),
                               bname=ua.QualifiedName("CurrentState", 0), instantiate_optional=False)
    await _mandatory(cur)
    await _mandatory_tree(cur)
    await cur.write_value(ua.LocalizedText("Idle"))
    await (await cur.get_child("0:Id")).write_value(ua.Variant(state_node_id(idx, State.IDLE), ua.VariantType.NodeId))
    await _variable(cur, f"{EXEC_SM}.CurrentState.Number", idx, "Number", int(State.IDLE),
                    ua.VariantType.UInt32, bname_ns=0, prop=True)
    for state in State:
        st_type = I.InitialStateType if state is State.IDLE else I.StateType
        st = await smt.add_object(state_node_id(idx, state), ua.QualifiedName(state.label, idx),
                                  objecttype=ua.NodeId(st_type))
        number = await st.get_child("0:StateNumber")
        await number.write_value(ua.Variant(int(state), ua.VariantType.UInt32))
    for number, (source, target) in enumerate(harmonized_transitions(), start=1):
        tr = await smt.add_object(transition_node_id(idx, source, target),
                                  ua.QualifiedName(f"{source.label}To{target.label}", idx),
                                  objecttype=ua.NodeId(I.TransitionType))
        tn = await tr.get_child("0:TransitionNumber")
        await tn.write_value(ua.Variant(number, ua.VariantType.UInt32))
        await tr.add_reference(state_node_id(idx, source), ua.NodeId(I.FromState), True, bidirectional=False)
        await tr.add_reference(state_node_id(idx, target), ua.NodeId(I.ToState), True, bidirectional=False)
    return smt


async def build_type_model(server: Server, idx: int) -> None:
    """Create every type of our model in namespace ``idx`` (for export, not for serving)."""
    objects_types = server.get_node(ua.NodeId(I.BaseObjectType))
    folder_type = ua.NodeId(I.FolderType)

    # IsRealizedBy: Capability -> Skill
    nonhier = server.get_node(ua.NodeId(I.NonHierarchicalReferences))
    await nonhier.add_reference_type(ua.NodeId("IsRealizedBy", idx), ua.QualifiedName("IsRealizedBy", idx),
                                     symmetric=False, inversename="Realizes")

    # Condition variables: Boolean with Expression and Predicate properties
    bdv = server.get_node(ua.NodeId(I.BaseDataVariableType))
    cvt = await bdv.add_variable_type(ua.NodeId("ConditionVariableType", idx),
                                      ua.QualifiedName("ConditionVariableType", idx), ua.NodeId(I.Boolean))
    await cvt.write_value_rank(ua.ValueRank.Scalar)  # asyncua's default, 0, means "one or more dimensions"
    await _variable(cvt, "ConditionVariableType.Expression", idx, "Expression", "", ua.VariantType.String, prop=True)
    await _variable(cvt, "ConditionVariableType.Predicate", idx, "Predicate", "", ua.VariantType.String, prop=True)

    # Skill parameters: what a client must know to start a skill, beside type, unit and range
    pvt = await bdv.add_variable_type(ua.NodeId("SkillParameterType", idx),
                                      ua.QualifiedName("SkillParameterType", idx), ua.NodeId(I.BaseDataType))
    await pvt.write_value_rank(ua.ValueRank.Any)  # a parameter is a scalar or a fixed-length array
    await _variable(pvt, f"SkillParameterType.{REQUIRED_PROPERTY}", idx, REQUIRED_PROPERTY, False,
                    ua.VariantType.Boolean, prop=True)
    unset = await pvt.add_property(ua.NodeId(f"SkillParameterType.{UNSET_PROPERTY}", idx),
                                   ua.QualifiedName(UNSET_PROPERTY, idx), ua.Variant(), datatype=ua.NodeId(I.Number))
    await unset.set_modelling_rule(False)  # Optional: only a parameter that declares ``unset`` has it

    cap = await objects_types.add_object_type(ua.NodeId("CapabilityType", idx), ua.QualifiedName("CapabilityType", idx))
    await _variable(cap, "CapabilityType.Description", idx, "Description", "", ua.VariantType.String, prop=True)

    # Transition events
    pte = server.get_node(ua.NodeId(I.ProgramTransitionEventType))
    ste = await pte.add_object_type(ua.NodeId("SkillTransitionEventType", idx),
                                    ua.QualifiedName("SkillTransitionEventType", idx))
    for name in ("FromStateCur", "ToStateCur"):
        await _variable(ste, f"SkillTransitionEventType.{name}", idx, name, 0, ua.VariantType.UInt32, prop=True)
    await _variable(ste, "SkillTransitionEventType.SkillName", idx, "SkillName", "", ua.VariantType.String, prop=True)

    exec_sm = await _build_exec_state_machine(server, idx)

    # SkillType: Part 10 outside, harmonized state inside, MTP codes alongside
    psm = server.get_node(ua.NodeId(I.ProgramStateMachineType))
    skill = await psm.add_object_type(ua.NodeId("SkillType", idx), ua.QualifiedName("SkillType", idx))
    for name in PART10_METHODS:
        m = await skill.add_method(ua.NodeId(f"SkillType.{name}", idx), ua.QualifiedName(name, 0), None, [], [])
        await _mandatory(m)
    abort = await skill.add_method(ua.NodeId("SkillType.Abort", idx), ua.QualifiedName("Abort", idx), None, [], [])
    await _mandatory(abort)
    frd = await skill.add_object(ua.NodeId("SkillType.FinalResultData", idx), ua.QualifiedName("FinalResultData", 0),
                                 objecttype=ua.NodeId(I.BaseObjectType))
    await _mandatory(frd)
    es = await skill.add_object(ua.NodeId("SkillType.ExecutionState", idx), ua.QualifiedName("ExecutionState", idx),
                                objecttype=exec_sm.nodeid)
    await _mandatory(es)
    # the harmonized transitions are reported as events; a LastTransition nobody writes would read Null
    await (await es.get_child("0:LastTransition")).delete(recursive=True)
    await _mandatory_tree(es)
    for name in ("StateCur", "CommandEn"):
        await _variable(skill, f"SkillType.{name}", idx, name, 0, ua.VariantType.UInt32)
    op = await _variable(skill, "SkillType.CommandOp", idx, "CommandOp", 0, ua.VariantType.UInt32)
    await op.set_writable(True)
    for name in ("ParameterSet", "Preconditions", "Invariants", "Postconditions"):
        f = await skill.add_object(ua.NodeId(f"SkillType.{name}", idx), ua.QualifiedName(name, idx), objecttype=folder_type)
        await _mandatory(f)
    await _variable(skill, "SkillType.Result", idx, "Result", "None", ua.VariantType.String)
    await _variable(skill, "SkillType.FailureReason", idx, "FailureReason", " ", ua.VariantType.String)
    await _variable(skill, "SkillType.LastRefusal", idx, "LastRefusal", " ", ua.VariantType.String)
    await _variable(skill, "SkillType.Priority", idx, "Priority", 0, ua.VariantType.Int32, prop=True)
    await _variable(skill, "SkillType.Cost", idx, "Cost", 1.0, ua.VariantType.Double, prop=True)

    # DeviceType: identification, state, conditions, capabilities, skills, methods
    dev = await objects_types.add_object_type(ua.NodeId("DeviceType", idx), ua.QualifiedName("DeviceType", idx))
    ident = await dev.add_object(ua.NodeId("DeviceType.Identification", idx), ua.QualifiedName("Identification", idx),
                                 objecttype=folder_type)
    await _mandatory(ident)
    for name in ("Manufacturer", "Model", "SerialNumber", "SoftwareRevision"):
        await _variable(ident, f"DeviceType.Identification.{name}", idx, name, " ", ua.VariantType.String, prop=True)
    for name in ("State", "Conditions", "Capabilities", "Skills", "Methods"):
        f = await dev.add_object(ua.NodeId(f"DeviceType.{name}", idx), ua.QualifiedName(name, idx), objecttype=folder_type)
        await _mandatory(f)
    # why the device's last call or write was refused (a device method's, a skill's, a state write's)
    await _variable(dev, "DeviceType.LastRefusal", idx, "LastRefusal", " ", ua.VariantType.String)


async def generate_nodeset(path: Path = NODESET_PATH) -> str:
    """Build the type model in a fresh (unstarted) server and export our namespace to ``path``."""
    server = Server()
    await server.init()
    idx = await server.register_namespace(TYPES_URI)
    await build_type_model(server, idx)
    path.parent.mkdir(parents=True, exist_ok=True)
    await server.export_xml_by_ns(str(path), [TYPES_URI], export_values=True)
    return path.read_text(encoding="utf-8")


async def load_type_model(server: Server, path: Path = NODESET_PATH) -> int:
    """Import our NodeSet2 into ``server`` and return the types namespace index."""
    await server.import_xml(str(path))
    return int(await server.get_namespace_index(TYPES_URI))


def generated_text() -> str:
    """A fresh generation, as text (for the test that the committed file is current)."""
    with tempfile.TemporaryDirectory() as tmp:
        return asyncio.run(generate_nodeset(Path(tmp) / "types.xml"))


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    path = Path(args[0]) if args else NODESET_PATH
    asyncio.run(generate_nodeset(path))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
