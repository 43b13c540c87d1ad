# The vacuum gripper of the box-transfer cell (transfer/cell.yaml): a suction cup, the box and the
# two slides' station tops in its own pybullet world (opcua_skills/drivers/vacuum_gripper.py).
# Grip's precondition and both postconditions read the simulation: where the box is, whether the
# cup holds it (a pybullet constraint made only on contact), whether it rests on a station top.
device: Gripper
driver: vacuum_gripper
description: Vacuum gripper with a simulated box; grips on contact, releases onto a station.
identification:
  manufacturer: opcua-skills
  model: SimVac-1
  serial_number: VG-0001
  software_revision: 0.1.0
sim:
  speed: 1.0                    # 1.0 real time, a factor, or "max"
  dt: 0.004166666666666667      # 1/240 s
  pick_station: [0.5, -0.3, 0.25]    # x, y, top z (m): the infeed slide's station
  place_station: [0.5, 0.3, 0.25]    # the outfeed slide's station
  box_size_m: 0.05
  box_mass_kg: 0.2
  contact_m: 0.003              # the vacuum holds when the cup is this close to the box
  cup_velocity_m_s: 0.5
  settle_s: 0.2                 # before releasing, the carried box settles under the cup
  sample_period_s: 0.02
state:
  BoxX:       {type: Double, unit: m, description: The box's centre (simulated)}
  BoxY:       {type: Double, unit: m}
  BoxZ:       {type: Double, unit: m}
  Vacuum:     {type: Boolean}
  Holding:    {type: Boolean, description: The cup holds the box}
  BoxOnPick:  {type: Boolean, description: The box rests on the pick station (contact)}
  BoxOnPlace: {type: Boolean, description: The box rests on the place station (contact)}
picture:                      # the dashboard's picture: the box where the gripper says it is
  poses: {box: [BoxX, BoxY, BoxZ]}
conditions:
  BoxAtPick: {predicate: box.at_pick, expr: "BoxOnPick and not Holding"}
  CupAtBox:
    predicate: gripper.cup_at_box
    expr: "abs(Grip.X - BoxX) <= 0.01 and abs(Grip.Y - BoxY) <= 0.01 and not Holding"
    description: The grip point is above the box
  Holding:   {predicate: gripper.holding, expr: "Holding"}
  BoxPlaced: {predicate: box.at_place, expr: "BoxOnPlace and not Holding"}
capabilities:
  Handling: {realized_by: [Grip, Release], description: Pick up and put down a box by vacuum}
skills:
  Grip:
    description: Cup to (X, Y, Z), vacuum on; holds the box if the cup touches it, fails otherwise.
    parameters:
      X: {type: Double, unit: m, min: -1.0, max: 1.0, default: 0.5}
      Y: {type: Double, unit: m, min: -1.0, max: 1.0, default: -0.3}
      Z: {type: Double, unit: m, min: 0.0, max: 1.3, default: 0.3}
    pre: [CupAtBox]
    post: [Holding]
    results:
      Held: {type: Boolean}
  Release:
    description: Carry the held box to (X, Y, Z), vacuum off, wait until the box rests.
    parameters:
      X: {type: Double, unit: m, min: -1.0, max: 1.0, default: 0.5}
      Y: {type: Double, unit: m, min: -1.0, max: 1.0, default: 0.3}
      Z: {type: Double, unit: m, min: 0.0, max: 1.3, default: 0.302}
    pre: [Holding]
    post: [BoxPlaced]
    results:
      BoxPosition: {type: Double, unit: m, length: 3}
methods:
  ResetBox:
    description: Vacuum off and the box back on the pick station (for the next run).
