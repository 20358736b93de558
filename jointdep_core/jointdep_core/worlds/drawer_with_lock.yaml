# Tab. II "drawer with lock": the drawer opens only while its key stands in a 20 degree window.
name: drawer_with_lock
joints:
  drawer: {type: prismatic, lower: 0.0, upper: 0.4, position: [0.80, 0.00, 0.70], axis: [-1, 0, 0],
          object: drawer, friction: 5.0}
  key:    {type: revolute, lower: 0.0, upper: 3.1416, position: [0.78, 0.10, 0.78], axis: [-1, 0, 0],
          object: drawer, parent: drawer, friction: 0.05,
          feedback: [{from: 0.6, to: 0.949, friction: 0.3}]}
locks:
  - {slave: drawer, master: key, free_when: [[0.6, 0.949]]}
