# The safety base (the paper's BASE): the emergency stop and its acknowledgement.
# Buttons are device methods (the dashboard calls them); Acknowledge is also a skill, whose
# postcondition SafetyOk (predicate safety.ok) lets the planner restore safety once the
# emergency stop has been released.
device: Safety
driver: safety_base
description: Safety base with an emergency stop that must be released and acknowledged.
identification:
  manufacturer: opcua-skills
  model: SimSafety-1
  serial_number: SB-0001
  software_revision: 0.1.0
options:
  acknowledge_s: 0.2            # how long the Acknowledge skill takes
state:
  EmergencyStop: {type: Boolean, description: The emergency stop is pressed (latched)}
  Acknowledged:  {type: Boolean, initial: true, description: The last trip has been acknowledged}
  TripCount:     {type: UInt32}
  LastTrip:      {type: String, description: Why the last trip happened}
conditions:
  SafetyOk:         {predicate: safety.ok, expr: "not EmergencyStop and Acknowledged", description: safety is ok}
  EStopReleased:    {predicate: safety.estop_released, expr: "not EmergencyStop",
                     description: release the emergency stop}
alarms:
  EmergencyStop: {when: "EmergencyStop", type: TripAlarm, severity: 1000, message: Emergency stop pressed}
capabilities:
  SafetyRecovery: {realized_by: [Acknowledge]}
skills:
  Acknowledge:
    description: Acknowledge a released emergency stop; afterwards SafetyOk holds.
    pre: [EStopReleased]
    post: [SafetyOk]
methods:
  TriggerEmergencyStop:
    description: Press the emergency stop (SafetyOk becomes false at once).
  ReleaseEmergencyStop:
    description: Release the emergency stop; it still needs an acknowledgement.
  AcknowledgeSafety:
    description: The acknowledge button; refused (BadInvalidState) while the emergency stop is pressed.
