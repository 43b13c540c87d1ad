# A second cell, not the paper's: two linear slides, an arm and a vacuum gripper move a box from
# the infeed slide's station to the outfeed slide's. `opcua-skills cell up` serves it,
# `opcua-skills cell run` runs transfer.xml on it; `run --goal box.at_place` plans the
# gripper's part from the simulation's state.
cell: BoxTransfer
description: Move a box from the infeed slide to the outfeed slide with a vacuum gripper.
devices:
  - {file: slidein.yaml,  port: 4871, place: [0.2, -0.3, 0.19]}    # at 0.3 m under the pick station
  - {file: slideout.yaml, port: 4872, place: [-0.2, 0.3, 0.19]}    # at 0.7 m under the place station
  - {file: picker.yaml,   port: 4873}
  - {file: gripper.yaml,  port: 4874}
task:
  description: Both slides to their stations, then the box from the infeed to the outfeed station.
  tree: transfer.xml
