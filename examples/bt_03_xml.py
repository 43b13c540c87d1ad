#!/usr/bin/env python3
"""bt_03: BehaviorTree.CPP v4 XML. Register a node type with ports, load a tree with {key}
remapping and a SubTree, tick it, and write it back (Groot2 opens the output)."""

from __future__ import annotations

from opcua_skills.bt import Action, Blackboard, InputPort, OutputPort, Status
from opcua_skills.bt.render import render_text
from opcua_skills.bt.xml import NodeRegistry, dump_xml, load_xml

XML = """
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence name="Task">
      <AskTarget Answer="{goal}"/>
      <SubTree ID="MoveTo" target="{goal}"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="MoveTo">
    <Fallback>
      <ExpressionCondition name="AtTarget" expression="Position == target"/>
      <MoveAbsolute Target="{target}" Reached="{Position}"/>
    </Fallback>
  </BehaviorTree>
</root>
"""


class AskTarget(Action):
    ports = (OutputPort("Answer", float, "the target the operator entered"),)

    def on_start(self) -> Status:
        self.set_output("Answer", 0.4)
        return Status.SUCCESS


class MoveAbsolute(Action):
    ports = (InputPort("Target", float, description="m"), OutputPort("Reached", float))

    def on_start(self) -> Status:
        self.set_output("Reached", self.get_input("Target"))
        return Status.SUCCESS


def main() -> None:
    registry = NodeRegistry()
    registry.register("AskTarget", AskTarget)
    registry.register("MoveAbsolute", MoveAbsolute)
    tree = load_xml(XML, registry, Blackboard())
    print(tree.tick())
    print(render_text(tree), end="")
    print(dump_xml(tree, registry), end="")


if __name__ == "__main__":
    main()
