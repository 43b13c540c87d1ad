#!/usr/bin/env python3
"""bt_01: the first tree. A Sequence of a condition and an action, ticked by hand.

Users implement hooks (on_start / on_running / on_halted), never tick().
"""

from __future__ import annotations

from opcua_skills.bt import Action, Condition, Sequence, Status
from opcua_skills.bt.render import render_text


class Count(Action):
    """RUNNING for three ticks, then SUCCESS."""

    def on_start(self) -> Status:
        self.n = 0
        return Status.RUNNING

    def on_running(self) -> Status:
        self.n += 1
        return Status.SUCCESS if self.n >= 3 else Status.RUNNING

    def on_halted(self) -> None:
        print("  halted")


def main() -> None:
    tree = Sequence("Task", [Condition(lambda: True, name="Ready"), Count("Count")])
    for i in range(1, 6):
        status = tree.tick()
        print(f"tick {i}: {status}")
        print(render_text(tree), end="")
        if status is not Status.RUNNING:
            break


if __name__ == "__main__":
    main()
