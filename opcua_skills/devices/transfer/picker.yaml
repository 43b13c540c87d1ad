# The arm of the box-transfer cell (transfer/cell.yaml): the robot_arm driver under its own names.
device: Picker
driver: robot_arm
description: Simulated 7-axis arm that carries the vacuum gripper between the two slides.
identification:
  manufacturer: opcua-skills
  model: SimArm-iiwa7
  serial_number: RB-0002
  software_revision: 0.1.0
sim:
  speed: 1.0                         # 1.0 real time, a factor, or "max"
  dt: 0.004166666666666667           # 1/240 s
  home_pose_rad: [0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0]
  max_joint_velocity_rad_s: 1.5
  max_joint_acceleration_rad_s2: 3.0
  position_gain: 0.3                 # pybullet POSITION_CONTROL gains
  velocity_gain: 1.0
  ik_tolerance_m: 0.00001            # IK iterates until the TCP is this close (in the kinematic model)
  tcp_tolerance_m: 0.0002            # a MoveTo ends when the real TCP is this close and at rest
  joint_tolerance_rad: 0.0002
  settle_timeout_s: 2.0
  sample_period_s: 0.02              # state variables follow the simulation at 50 Hz
  # the Reachable condition below is this region: around the shoulder (0, 0, 0.36),
  # 0.4 m <= distance <= 0.8 m, Z >= 0.05 m, at least 0.1 m off the base axis
state:
  JointPositions: {type: Double, unit: rad, length: 7}
  TcpPosition:    {type: Double, unit: m, length: 3, description: "End-effector position [x, y, z]"}
  TcpX:           {type: Double, unit: m}
  TcpY:           {type: Double, unit: m}
  TcpZ:           {type: Double, unit: m}
  Moving:         {type: Boolean}
  HomeError:      {type: Double, unit: rad, description: Largest joint deviation from the home pose}
  JointsError:    {type: Double, unit: rad, description: Largest joint deviation from MoveJoints.Joints}
picture:                             # the dashboard's picture: this state drives the model
  joints: {arm: JointPositions}
conditions:
  Reachable:
    predicate: picker.reachable
    expr: "Z >= 0.05 and X*X + Y*Y >= 0.01 and 0.16 <= X*X + Y*Y + (Z - 0.36)*(Z - 0.36) <= 0.64"
    description: The MoveTo target lies in the workspace the arm reaches
  AtTarget:
    predicate: picker.at_target
    expr: "(TcpX - X)*(TcpX - X) + (TcpY - Y)*(TcpY - Y) + (TcpZ - Z)*(TcpZ - Z) <= 0.000001"
    description: The TCP is within 1 mm of the MoveTo target
  AtHome:         {predicate: picker.at_home, expr: "HomeError <= 0.001"}
  JointsAtTarget: {predicate: picker.joints_at_target, expr: "JointsError <= 0.001"}
capabilities:
  Positioning:      {realized_by: [MoveTo], description: Bring the TCP to a point}
  JointPositioning: {realized_by: [MoveJoints]}
  Homing:           {realized_by: [Home]}
skills:
  MoveTo:
    description: Move the TCP to (X, Y, Z) through inverse kinematics and a joint-space motion.
    parameters:
      X: {type: Double, unit: m, min: -1.0, max: 1.0, default: 0.5}
      Y: {type: Double, unit: m, min: -1.0, max: 1.0, default: 0.0}
      Z: {type: Double, unit: m, min: 0.0, max: 1.3, default: 0.5}
      Velocity: {type: Double, unit: rad/s, min: 0.05, max: 1.5, default: 1.0, description: Largest joint velocity}
    pre: [Reachable]
    post: [AtTarget]
    results:
      ReachedPosition: {type: Double, unit: m, length: 3}
  MoveJoints:
    description: Move all seven joints to Joints (each within its limit).
    parameters:
      Joints: {type: Double, unit: rad, length: 7, min: -3.05, max: 3.05, default: [0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0]}
      Velocity: {type: Double, unit: rad/s, min: 0.05, max: 1.5, default: 1.0, description: Largest joint velocity}
    post: [JointsAtTarget]
    results:
      ReachedJoints: {type: Double, unit: rad, length: 7}
  Home:
    description: Move to the home pose.
    post: [AtHome]
