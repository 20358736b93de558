# Tab. II "cupboard with lock": the door opens only while its key stands in a 20 degree window.
name: cupboard_with_lock
joints:
  door: {type: revolute, lower: 0.0, upper: 1.5708, position: [0.80, -0.30, 0.90], axis: [0, 0, 1],
         object: cupboard, friction: 1.0}
  key:  {type: revolute, lower: 0.0, upper: 3.1416, position: [0.78, 0.15, 0.95], axis: [-1, 0, 0],
         object: cupboard, parent: door, friction: 0.05,
         feedback: [{from: 1.4, to: 1.749, friction: 0.3}]}
locks:
  - {slave: door, master: key, free_when: [[1.4, 1.749]]}
