"""The committed NodeSet2 equals a fresh generation and validates against the UANodeSet schema."""

from __future__ import annotations

from pathlib import Path

import xmlschema

from opcua_skills.server.typemodel import NODESET_PATH, generated_text

# The OPC Foundation's schema (MIT licensed, header intact), copied from shared/opcua-reference/.
XSD = Path(__file__).resolve().parents[1] / "fixtures" / "UANodeSet.xsd"


def test_committed_nodeset_is_current() -> None:
    assert NODESET_PATH.read_text(encoding="utf-8") == generated_text(), (
        "nodesets/ is stale: run `opcua-skills nodeset` and commit the result")


def test_nodeset_validates_against_uanodeset_xsd() -> None:
    assert XSD.exists(), f"reference schema missing at {XSD}"
    schema = xmlschema.XMLSchema(str(XSD))
    errors = list(schema.iter_errors(str(NODESET_PATH)))
    assert not errors, errors[:3]


def test_nodeset_declares_the_contract_types() -> None:
    text = NODESET_PATH.read_text(encoding="utf-8")
    for name in ("DeviceType", "CapabilityType", "SkillType", "SkillExecutionStateMachineType", "IsRealizedBy",
                 "SkillTransitionEventType", "ConditionVariableType"):
        assert f'NodeId="ns=1;s={name}"' in text, name
    assert '<Reference ReferenceType="HasSubtype" IsForward="false">i=2391</Reference>' in text
