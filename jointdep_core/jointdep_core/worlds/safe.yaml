# A safe: the door opens only while its handle is turned down to the end (80-90 degrees) and, at the
# same time, the combination dial stands in its 12 degree window (124-136 degrees of 0-270); detents in
# the dial and the handle mark the window edges. The door has two masters, handle and dial.
name: safe
joints:
  door:   {type: revolute, lower: 0.0, upper: 1.7453, position: [0.80, -0.25, 0.60], axis: [0, 0, 1],
           object: safe, friction: 1.0}
  handle: {type: revolute, lower: 0.0, upper: 1.5708, position: [0.76, 0.05, 0.62], axis: [-1, 0, 0],
           object: safe, parent: door, friction: 0.1, feedback: [{from: 1.3963, to: 1.5708, friction: 0.6}]}
  dial:   {type: revolute, lower: 0.0, upper: 4.7124, position: [0.76, -0.05, 0.72], axis: [-1, 0, 0],
           object: safe, parent: door, friction: 0.05, feedback: [{from: 2.1642, to: 2.3736, friction: 0.3}]}
locks:
  - {slave: door, master: handle, free_when: [[1.3963, 1.5708]]}
  - {slave: door, master: dial, free_when: [[2.1642, 2.3736]]}
