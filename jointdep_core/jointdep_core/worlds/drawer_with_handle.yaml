# Tab. II "drawer with handle": the drawer opens only while its handle is turned to the upper limit.
name: drawer_with_handle
joints:
  drawer: {type: prismatic, lower: 0.0, upper: 0.4, position: [0.80, 0.00, 0.70], axis: [-1, 0, 0],
           object: drawer, friction: 5.0}
  handle: {type: revolute, lower: 0.0, upper: 1.5708, position: [0.78, 0.00, 0.76], axis: [-1, 0, 0],
           object: drawer, parent: drawer, friction: 0.1,
           feedback: [{from: 1.4, to: 1.5708, friction: 0.6}]}
locks:
  - {slave: drawer, master: handle, free_when: [[1.4, 1.5708]]}
