# Tab. II "cupboard with handle": the door opens only while its handle is turned to the upper limit.
name: cupboard_with_handle
joints:
  door:   {type: revolute, lower: 0.0, upper: 1.5708, position: [0.80, -0.30, 0.90], axis: [0, 0, 1],
           object: cupboard, friction: 1.0}
  handle: {type: revolute, lower: 0.0, upper: 1.5708, position: [0.78, 0.20, 1.00], axis: [-1, 0, 0],
           object: cupboard, parent: door, friction: 0.1,
           feedback: [{from: 1.4, to: 1.5708, friction: 0.6}]}
locks:
  - {slave: door, master: handle, free_when: [[1.4, 1.5708]]}
