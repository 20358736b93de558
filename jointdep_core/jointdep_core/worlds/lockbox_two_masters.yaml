# The authors' lockbox with locks both ways: as lockbox_chain (bolt i turns only while bolt i-1 stands
# at 160-180 degrees), and in addition bolt i (i = 1..3) is locked while bolt i+1 stands at 160-180,
# and bolt0 while bolt1 does. So bolt1..bolt3 each have two masters; a lock names where its master
# leaves the slave free: [0, 160] degrees for "locked while the master is in 160-180".
name: lockbox_two_masters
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
  - {slave: bolt0, master: bolt1, free_when: [[0.0, 2.7925]]}
  - {slave: bolt1, master: bolt0, free_when: [[2.7925, 3.1416]]}
  - {slave: bolt1, master: bolt2, free_when: [[0.0, 2.7925]]}
  - {slave: bolt2, master: bolt1, free_when: [[2.7925, 3.1416]]}
  - {slave: bolt2, master: bolt3, free_when: [[0.0, 2.7925]]}
  - {slave: bolt3, master: bolt2, free_when: [[2.7925, 3.1416]]}
  - {slave: bolt3, master: bolt4, free_when: [[0.0, 2.7925]]}
  - {slave: bolt4, master: bolt3, free_when: [[2.7925, 3.1416]]}
