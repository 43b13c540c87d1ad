"""Browse decodes the wire into the specs of the device file (one contract on both ends)."""

from __future__ import annotations

from collections.abc import AsyncIterator

import pytest
import pytest_asyncio
from asyncua import Client, ua

from opcua_skills.client import Module
from opcua_skills.client.browse import browse_devices
from opcua_skills.client.connection import Connection
from opcua_skills.contract import REQUIRED_PROPERTY, TYPES_URI, UNSET_PROPERTY, is_unset
from opcua_skills.model import ParameterSpec, load_device
from opcua_skills.server import DeviceServer

pytestmark = pytest.mark.asyncio(loop_scope="module")

PANEL = """
device: Panel
state:
  Entry: {type: Double, unit: mm, min: 0, max: 10, writable: true, description: the operator's answer}
  Code:  {type: Int16, length: 3}
conditions:
  Known: {predicate: panel.known, expr: "Ask.Id >= 0"}
skills:
  Ask:
    parameters:
      Id:     {type: Int32, min: 0, max: 99, default: -1, unset: -1}
      Prompt: {type: String, required: true}
      Weights: {type: Float, length: 2, default: [0.5, 1.5]}
      Gain:   {type: Double, default: 2.0}
    post: [Known]
    results: {Answer: {type: Double, unit: mm}}
methods:
  Confirm: {inputs: {Value: {type: Double}, Codes: {type: Byte, length: 2}}}
"""


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def panel() -> AsyncIterator[DeviceServer]:
    async with DeviceServer(load_device("panel.yaml", text=PANEL), journal=None) as server:
        yield server


async def test_browse_decodes_the_served_specs(panel: DeviceServer) -> None:
    async with Connection(panel.endpoint) as conn:
        (dev,) = await browse_devices(conn)
    served, browsed = panel.spec, dev.spec
    for name, var in served.state.items():
        got = browsed.state[name]
        assert (got.type, got.unit, got.min, got.max, got.length, got.writable, got.description) == (
            var.type, var.unit, var.min, var.max, var.length, var.writable, var.description), name
    for name, cond in served.conditions.items():
        assert (browsed.conditions[name].expr, browsed.conditions[name].predicate) == (cond.expr, served.predicate(name))
    ask, served_ask = browsed.skills["Ask"], served.skills["Ask"]
    assert (ask.pre, ask.inv, ask.post) == (served_ask.pre, served_ask.inv, served_ask.post)
    for name, p in served_ask.parameters.items():
        got = ask.parameters[name]
        assert isinstance(got, ParameterSpec)
        assert (got.type, got.unit, got.min, got.max, got.length, got.unset, got.required) == (
            p.type, p.unit, p.min, p.max, p.length, p.unset, p.required), name
    assert ask.parameters["Id"].default == -1 and is_unset(ask.parameters["Id"], ask.parameters["Id"].default)
    assert ask.parameters["Weights"].default == [0.5, 1.5]
    assert (ask.results["Answer"].type, ask.results["Answer"].unit) == ("Double", "mm")
    confirm = browsed.methods["Confirm"].inputs
    assert (confirm["Value"].type, confirm["Codes"].type, confirm["Codes"].length) == ("Double", "Byte", 2)
    assert dev.nodes.skills["Ask"].parameters["Id"] == ua.NodeId("Panel.Skills.Ask.ParameterSet.Id", panel.idx)


async def test_parameters_publish_required_and_unset_in_the_type_model(panel: DeviceServer) -> None:
    async with Client(panel.endpoint) as c:
        tidx = await c.get_namespace_index(TYPES_URI)
        pset = "Panel.Skills.Ask.ParameterSet"
        node = c.get_node(ua.NodeId(f"{pset}.Id", panel.idx))
        assert (await node.read_type_definition()) == ua.NodeId("SkillParameterType", tidx)
        assert await (await node.get_child(f"{tidx}:{UNSET_PROPERTY}")).read_value() == -1
        assert await (await node.get_child(f"{tidx}:{REQUIRED_PROPERTY}")).read_value() is False
        prompt = c.get_node(ua.NodeId(f"{pset}.Prompt", panel.idx))
        assert await (await prompt.get_child(f"{tidx}:{REQUIRED_PROPERTY}")).read_value() is True
        assert not [ch for ch in await prompt.get_children() if (await ch.read_browse_name()).Name == UNSET_PROPERTY]


async def test_unset_value_from_a_port_keeps_the_parameterset_value(panel: DeviceServer) -> None:
    """A port holding the parameter's unset value sends a Null argument: Start uses ParameterSet."""
    from opcua_skills.bt import Sequence

    async with Module.connect([panel.endpoint]) as module:
        ask = module.devices["Panel"].skills["Ask"]
        await module.connections[panel.endpoint].write(ask.nodes.parameters["Id"], ua.Variant(7, ua.VariantType.Int32))
        result = await module.run(Sequence("T", [module.skill("Panel.Ask", Id=-1, Prompt="which?")]), timeout=10)
        assert result.ok, result
        assert panel.skills["Ask"].parameter_values()["Id"] == 7


async def test_float_port_not_set_is_none_and_keeps_the_parameterset_value(panel: DeviceServer) -> None:
    """"Not set" is None end to end, for a float parameter too (no NaN stands in for it)."""
    from opcua_skills.bt import Sequence

    async with Module.connect([panel.endpoint]) as module:
        ask = module.devices["Panel"].skills["Ask"]
        await module.connections[panel.endpoint].write(ask.nodes.parameters["Gain"],
                                                       ua.Variant(3.5, ua.VariantType.Double))
        leaf = module.skill("Panel.Ask", Id=3, Prompt="which?")
        leaf.setup()
        assert leaf.get_input("Gain") is None
        result = await module.run(Sequence("T", [leaf]), timeout=10)
        assert result.ok, result
        assert panel.skills["Ask"].parameter_values()["Gain"] == 3.5
