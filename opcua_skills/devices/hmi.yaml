# The operator panel of the paper's example: GetAxisPosition asks the operator for the axis'
# target position. Its postcondition has the predicate axis.target_set, so backchaining and
# skill_lookup find it for the axis' failed precondition TargetSet; the orchestrator maps its
# result Position to Axis.MoveAbsolute.Target.
device: HMI
driver: operator_panel
description: Operator panel - asks an operator for values and returns them as skill results.
identification:
  manufacturer: opcua-skills
  model: SimPanel-1
  serial_number: HMI-0001
  software_revision: 0.1.0
state:
  Request:        {type: String, description: "The question shown to the operator ('' when none)"}
  Waiting:        {type: Boolean, description: A request waits for the operator}
  Entry:          {type: Double, unit: m, min: 0.0, max: 1.0, writable: true,
                   description: The operator's entry; Confirm() submits it}
  Position:       {type: Double, unit: m, description: The last confirmed position}
  TargetProvided: {type: Boolean, description: A confirmed position is available (Clear resets it)}
conditions:
  AxisTargetKnown: {predicate: axis.target_set, expr: "TargetProvided",
                    description: The operator has provided the axis target position}
  OperatorWaiting: {predicate: hmi.waiting, expr: "Waiting"}
capabilities:
  OperatorInput: {realized_by: [GetAxisPosition], description: Ask the operator for a value}
skills:
  GetAxisPosition:
    description: Ask the operator for the axis target position and wait for the confirmation.
    parameters:
      Prompt:  {type: String, default: "Enter the axis target position (m)"}
      Timeout: {type: Double, unit: s, min: 0.0, max: 86400.0, default: 0.0, description: "0: wait forever"}
    post: [AxisTargetKnown]
    results:
      Position: {type: Double, unit: m}
methods:
  Confirm:
    description: Submit the value in Entry as the answer to the waiting request.
  ConfirmPosition:
    description: Enter and submit a position in one call.
    inputs:
      Position: {type: Double, unit: m, min: 0.0, max: 1.0}
  Cancel:
    description: Decline the waiting request; GetAxisPosition fails.
  Clear:
    description: Forget the provided position (TargetProvided = False), e.g. for the next part.
