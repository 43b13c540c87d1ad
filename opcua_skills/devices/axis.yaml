# The linear axis of the paper's example: a prismatic joint simulated in pybullet.
# Its precondition TargetSet is achieved by the HMI's GetAxisPosition (predicate axis.target_set);
# its invariant NoError + PoweredOn is restored by Reset and PowerOn.
device: Axis
driver: linear_axis
description: Simulated linear axis (prismatic joint) with a power stage and drive faults.
identification:
  manufacturer: opcua-skills
  model: SimAxis-1
  serial_number: AX-0001
  software_revision: 0.1.0
sim:
  speed: 1.0                    # 1.0 real time, a factor, or "max" (as fast as possible)
  dt: 0.004166666666666667      # 1/240 s
  stroke_m: 1.0                 # soft limits 0..stroke (the hard stops are 1 cm outside)
  max_velocity_m_s: 0.5         # never exceeded
  max_acceleration_m_s2: 2.0
  max_force_n: 200.0
  carriage_mass_kg: 5.0
  position_gain_1_s: 20.0       # velocity command = feed-forward + gain * (commanded - measured)
  following_error_m: 0.01       # commanded vs. measured beyond this: error 1, motion stops
  in_position_m: 0.0002         # a move ends when within this and at rest
  homing_velocity_m_s: 0.1
  power_on_s: 0.2
  reset_s: 0.1
  sample_period_s: 0.02         # state variables follow the simulation at this period (50 Hz)
  initial_position_m: 0.0
state:
  Position:   {type: Double, unit: m, description: Measured carriage position}
  Velocity:   {type: Double, unit: m/s, description: Measured carriage velocity}
  Command:    {type: Double, unit: m, description: Commanded position (the set-point generator)}
  PoweredOn:  {type: Boolean, description: The power stage is on (off = brake holds)}
  Homed:      {type: Boolean, description: Homing has completed (the encoder is absolute afterwards)}
  Moving:     {type: Boolean}
  Blocked:    {type: Boolean, description: An obstacle jams the carriage (see the Block method)}
  Error:      {type: Boolean}
  ErrorCode:  {type: UInt32, description: "0 none, 1 following error, 2 drive fault (injected)"}
  ErrorText:  {type: String}
picture:                      # the dashboard's picture: this state drives the model
  joints: {slide: Position}
conditions:
  TargetSet:  {predicate: axis.target_set, expr: "Target >= 0", description: The target position has been given}
  PoweredOn:  {predicate: axis.powered, expr: "PoweredOn", description: the axis is powered}
  PoweredOff: {predicate: axis.powered_off, expr: "not PoweredOn"}
  NoError:    {predicate: axis.no_error, expr: "not Error", description: the axis has no fault}
  AtTarget:   {predicate: axis.at_target, expr: "abs(Position - Target) <= 0.001",
               description: the axis is at its target}
  AtHome:     {predicate: axis.at_home, expr: "Homed and abs(Position) <= 0.001"}
alarms:
  DriveFault:     {when: "ErrorCode == 2", type: OffNormalAlarm, severity: 800, message: Drive fault}
  FollowingError: {when: "ErrorCode == 1", type: OffNormalAlarm, severity: 700, message: Following error}
  AxisBlocked:    {when: "Blocked", type: OffNormalAlarm, severity: 600, message: An obstacle blocks the carriage}
capabilities:
  Positioning: {realized_by: [MoveAbsolute], description: Move the carriage to a position}
  Homing:      {realized_by: [Home]}
  PowerControl: {realized_by: [PowerOn, PowerOff]}
  ErrorRecovery: {realized_by: [Reset]}
skills:
  MoveAbsolute:
    description: Move to Target at Velocity; fails on a following error or a drive fault.
    parameters:
      Target:   {type: Double, unit: m, min: 0.0, max: 1.0, default: -1.0, unset: -1.0, description: "-1: not set"}
      Velocity: {type: Double, unit: m/s, min: 0.01, max: 0.5, default: 0.2}
    pre: [TargetSet]
    inv: [NoError, PoweredOn]
    post: [AtTarget]
    results:
      ReachedPosition: {type: Double, unit: m}
  Home:
    description: Move to the home position 0 at the homing velocity and mark the axis homed.
    inv: [NoError, PoweredOn]
    post: [AtHome]
    results:
      ReachedPosition: {type: Double, unit: m}
  PowerOn:
    description: Switch the power stage on; the axis holds its position.
    pre: [NoError]
    post: [PoweredOn]
  PowerOff:
    description: Stop, then switch the power stage off (the brake holds).
    post: [PoweredOff]
  Reset:
    description: Acknowledge and clear the error; the power stays as it is.
    post: [NoError]
methods:
  Block:
    description: Jam the carriage where it stands (True) or free it (False); a move then fails with a following error.
    inputs:
      Blocked: {type: Boolean}
  InjectFault:
    description: Simulate a drive fault - Error, ErrorCode 2, and the power is cut (Reset then PowerOn recover).
