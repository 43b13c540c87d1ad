# A device without physics, for tests and first steps: `opcua-skills serve devices/station.yaml`.
device: Station
driver: testdouble
description: A test station whose skills take a configurable time and outcome.
identification: {manufacturer: opcua-skills, model: TestDouble-1, serial_number: TD-0001}
state:
  Position: {type: Double, unit: mm, description: Position of the station's slide}
  Counter:  {type: Int32, description: Finished skill runs}
  Error:    {type: Boolean, description: A fault that blocks the skills}
conditions:
  NoError:   {predicate: station.no_error, expr: "not Error"}
  TargetSet: {predicate: station.target_set, expr: "Target >= 0"}
  AtTarget:  {predicate: station.at_target, expr: "abs(Position - Target) <= 0.001"}
alarms:
  Fault: {when: "Error", type: OffNormalAlarm, severity: 700, message: The station reports an error}
capabilities:
  Positioning: {realized_by: [Move]}
  Counting:    {realized_by: [Count]}
skills:
  Move:
    description: Move the slide to Target in Duration seconds.
    parameters:
      Target:   {type: Double, unit: mm, min: 0.0, max: 100.0, default: -1.0, unset: -1.0}
      Duration: {type: Double, unit: s, min: 0.0, max: 60.0, default: 0.0}
    pre: [TargetSet]
    inv: [NoError]
    post: [AtTarget]
    results: {Reached: {type: Double, unit: mm}}
  Count:
    description: Count one run after Duration seconds.
    parameters:
      Duration: {type: Double, unit: s, min: 0.0, max: 60.0, default: 0.0}
    inv: [NoError]
    results: {Count: {type: Int32}}
  Fail:
    description: Always fails.
    inv: [NoError]
  Hang:
    description: Runs for an hour and ignores a halt for a while.
    parameters:
      HaltDelay: {type: Double, unit: s, min: 0.0, max: 3600.0, default: 10.0}
methods:
  SetError:
    description: Set or clear the Error flag (a test switch; a fault stays until cleared or Reset).
    inputs: {Error: {type: Boolean}}
  Reset:
    description: Reset the station after a fault, as its reset button does - clears Error, and with it the Fault alarm.
options:
  skills:
    Move:  {set: {Position: "$Target"}, results: {Reached: "$Target"}}
    Count: {results: {Count: "$Counter"}}
    Fail:  {outcome: failure, reason: "Fail always fails"}
    Hang:  {duration: 3600, ignore_halt: true, halt_delay: 10}
