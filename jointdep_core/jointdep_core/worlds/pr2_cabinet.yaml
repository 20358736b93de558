# The paper's real experiment (Sec. IV-D): an office cabinet drawer locked by a key that is also its handle.
name: pr2_cabinet
joints:
  drawer: {type: prismatic, lower: 0.0, upper: 0.35,   position: [0.60, 0.00, 0.75], axis: [-1, 0, 0],
           object: cabinet, friction: 5.0}
  key:    {type: revolute,  lower: 0.0, upper: 3.1416, position: [0.62, 0.00, 0.80], axis: [-1, 0, 0],
           object: cabinet, parent: drawer, friction: 0.05,
           feedback: [{from: 1.27, to: 1.62, friction: 0.30}]}
locks:
  - {slave: drawer, master: key, free_when: [[1.27, 1.62]]}
# The PR2's right gripper holds the key (robot: pr2): its tool frame on the key's axis, pointing into the lock.
grasp: {joint: key, position: [0.62, 0.00, 0.80], approach: [1, 0, 0], up: [0, 0, 1]}
