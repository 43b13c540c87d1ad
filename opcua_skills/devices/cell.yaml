# The paper's production module: a safety base, a linear axis, a robot arm and an operator panel,
# each its own OPC UA server. `opcua-skills cell up devices/cell.yaml` serves them;
# `opcua-skills demo` runs the task below on them.
cell: PaperModule
description: Skills composition example of Sidorenko et al. (BASE, AXIS, ROBOT, HMI).
devices:
  - {file: safety.yaml, port: 4841}
  - {file: axis.yaml,   port: 4842, place: [-0.5, -0.6, 0.0]}   # place: where it stands in the picture
  - {file: robot.yaml,  port: 4843}
  - {file: hmi.yaml,    port: 4844}
task:
  description: Move the axis to the operator's position, then the robot to its pose.
  goals: [safety.ok, axis.at_target, robot.at_target]
  parameters:
    Robot.MoveTo: {X: 0.45, Y: 0.1, Z: 0.55}
  dataflow:
    HMI.GetAxisPosition.Position: Axis.MoveAbsolute.Target
