# A second test double for tests/security: the parameter and state types the Station lacks.
device: Probe
driver: testdouble
state:
  Label:   {type: String, writable: true}
  Offsets: {type: Double, length: 3, writable: true}
  Counter: {type: Int32}
  Error:   {type: Boolean}
conditions:
  NoError: {expr: "not Error"}
skills:
  Configure:
    parameters:
      Name:    {type: String, default: none}
      Gain:    {type: Float, min: 0.0, max: 10.0, default: 1.0}
      Steps:   {type: Int32, min: 0, max: 100, default: 1}
      Pose:    {type: Double, length: 3, min: -1.0, max: 1.0}
      Enabled: {type: Boolean, default: true}
    inv: [NoError]
methods:
  Note: {inputs: {Text: {type: String}}}
