"""A run as BehaviorTree.CPP's .btlog (FileLogger2), read back by a reader written from the format."""

from __future__ import annotations

import asyncio
import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from opcua_skills.bt import AlwaysSuccess, Blackboard, Sequence, Status, SubTree
from opcua_skills.bt.btlog import BtLogWriter
from opcua_skills.bt.runner import Runner
from opcua_skills.bt.testing import TickCounter


def read_btlog(path: Path) -> tuple[ET.Element, int, list[tuple[int, int, int]]]:
    data = path.read_bytes()
    assert data[:18] == b"BTCPP4-FileLogger2" and data[18] == 1
    (n,) = struct.unpack_from("<i", data, 19)
    root = ET.fromstring(data[23 : 23 + n])
    (start,) = struct.unpack_from("<q", data, 23 + n)
    rest = data[31 + n :]
    assert len(rest) % 9 == 0
    records = []
    for i in range(0, len(rest), 9):
        usec = int.from_bytes(rest[i : i + 6], "little")
        uid, status = struct.unpack_from("<HB", rest, i + 6)
        records.append((usec, uid, status))
    return root, start, records


def test_a_run_is_written_as_a_btlog_that_names_every_node_by_uid(tmp_path: Path) -> None:
    act = TickCounter(1, name="act")
    tree = Sequence("main", [AlwaysSuccess("first"), SubTree(Sequence("inner", [act]), "Inner")])
    now = [100.0]
    path = tmp_path / "run.btlog"

    async def run() -> Status:
        runner = Runner(tree, period=0.01, blackboard=Blackboard())
        with BtLogWriter(tree, path, clock=lambda: now[0]) as log:
            runner.add_visitor(log)
            runner.add_visitor(lambda _t: now.__setitem__(0, now[0] + 0.5))
            return await runner.run_until_done(timeout=5)

    assert asyncio.run(run()) is Status.SUCCESS
    root, start, records = read_btlog(path)
    assert start == 100_000_000
    uid_of = {el.get("name") or el.get("ID"): int(el.get("_uid", "0")) for el in root.iter() if el.get("_uid")}
    assert uid_of == {"main": 1, "first": 2, "Inner": 3, "inner": 4, "act": 5}
    paths = [el.get("_fullpath") for el in root.iter("BehaviorTree")]
    assert paths == ["", "Inner::3"]
    # tick 1 (t=0): all RUNNING except first (SUCCESS); tick 2 (t=0.5 s): all SUCCESS
    assert records == [
        (0, 1, 1), (0, 2, 2), (0, 3, 1), (0, 4, 1), (0, 5, 1),
        (500_000, 1, 2), (500_000, 3, 2), (500_000, 4, 2), (500_000, 5, 2),
    ]


def test_a_btlog_path_must_end_in_btlog(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"\.btlog"):
        BtLogWriter(AlwaysSuccess(), tmp_path / "run.log")
