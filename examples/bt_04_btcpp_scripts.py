#!/usr/bin/env python3
"""bt_04: a BehaviorTree.CPP 4 tree as its users write it: Script, ScriptCondition, the _skipIf /
_onSuccess attributes, a LoopInt over a queue and a Switch on an enum, with our engine."""

from __future__ import annotations

import enum

from opcua_skills.bt import Blackboard, InputPort, Status, SyncAction
from opcua_skills.bt.render import render_text
from opcua_skills.bt.xml import NodeRegistry, load_xml

XML = """
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="done := 0; mode := AUTO"/>
      <LoopInt queue="3;1;2" value="{slot}">
        <Pick slot="{slot}" _onSuccess="done += 1" _skipIf="slot == 1"/>
      </LoopInt>
      <ScriptCondition code="done == 2"/>
      <Switch2 variable="{mode}" case_1="AUTO" case_2="MANUAL">
        <Script code="msg := 'automatic'"/>
        <Script code="msg := 'manual'"/>
        <AlwaysFailure/>
      </Switch2>
    </Sequence>
  </BehaviorTree>
</root>
"""


class Mode(enum.IntEnum):
    AUTO = 1
    MANUAL = 2


class Pick(SyncAction):
    ports = (InputPort("slot", int),)

    def run(self) -> bool:
        print(f"pick slot {self.get_input('slot')}")
        return True


def main() -> None:
    registry = NodeRegistry()
    registry.register("Pick", lambda name, remap: Pick(None, name=name, remap=remap), ports=Pick.ports)
    registry.register_enums(Mode)
    bb = Blackboard()
    tree = load_xml(XML, registry, bb)
    status = tree.tick()
    while status is Status.RUNNING:
        status = tree.tick()
    print(render_text(tree, ascii=True), end="")
    assert bb["done"] == 2 and bb["msg"] == "automatic", dict(bb.items())
    print(status)


if __name__ == "__main__":
    main()
