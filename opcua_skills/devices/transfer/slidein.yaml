# A linear slide of the box-transfer cell (transfer/cell.yaml): the linear_axis driver,
# its own names and predicates (slide_in.*).
device: SlideIn
driver: linear_axis
description: Linear slide that carries the box to or from the robot's station.
identification:
  manufacturer: opcua-skills
  model: SimSlide-1
  serial_number: SL-0001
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
  TargetSet:  {predicate: slide_in.target_set, expr: "Target >= 0", description: The target position has been given}
  PoweredOn:  {predicate: slide_in.powered, expr: "PoweredOn"}
  PoweredOff: {predicate: slide_in.powered_off, expr: "not PoweredOn"}
  NoError:    {predicate: slide_in.no_error, expr: "not Error"}
  AtTarget:   {predicate: slide_in.at_target, expr: "abs(Position - Target) <= 0.001"}
  AtHome:     {predicate: slide_in.at_home, expr: "Homed and abs(Position) <= 0.001"}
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
  InjectFault:
    description: Simulate a drive fault - Error, ErrorCode 2, and the power is cut.
  Block:
    description: Jam the carriage (True) or free it (False).
    inputs:
      Blocked: {type: Boolean}
