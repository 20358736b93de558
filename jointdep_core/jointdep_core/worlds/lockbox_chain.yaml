# The authors' public lockbox as a chain: five bolts (0-180 degrees) on a board of about 0.7 m, their
# places the lockbox file's (x, y) scaled by 0.1 m and laid on a table; bolt i (i = 1..4) turns only
# while bolt i-1 stands in its last 20 degrees (160-180), where a detent (higher friction) marks the edge.
name: lockbox_chain
joints:
  bolt0: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.80, -0.29, 0.75], axis: [0, 0, 1],
          object: lockbox, friction: 0.2, feedback: [{from: 2.7925, to: 3.1416, friction: 0.8}]}
  bolt1: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.88, -0.01, 0.75], axis: [0, 0, 1],
          object: lockbox, friction: 0.2, feedback: [{from: 2.7925, to: 3.1416, friction: 0.8}]}
  bolt2: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.88, 0.24, 0.75], axis: [0, 0, 1],
          object: lockbox, friction: 0.2, feedback: [{from: 2.7925, to: 3.1416, friction: 0.8}]}
  bolt3: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.60, 0.24, 0.75], axis: [0, 0, 1],
          object: lockbox, friction: 0.2, feedback: [{from: 2.7925, to: 3.1416, friction: 0.8}]}
  bolt4: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.42, 0.29, 0.75], axis: [0, 0, 1],
          object: lockbox, friction: 0.2, feedback: [{from: 2.7925, to: 3.1416, friction: 0.8}]}
locks:
  - {slave: bolt1, master: bolt0, free_when: [[2.7925, 3.1416]]}
  - {slave: bolt2, master: bolt1, free_when: [[2.7925, 3.1416]]}
  - {slave: bolt3, master: bolt2, free_when: [[2.7925, 3.1416]]}
  - {slave: bolt4, master: bolt3, free_when: [[2.7925, 3.1416]]}
