"""jointdep_sim: pybullet furniture with force feedback, and the fake PR2 node.

`jointdep_sim.simulation.Simulation` is the Python API (move, sweep, locked, step, wrench);
`jointdep_sim.fake_pr2` the node serving it over ROS; `urdf`, `hand`, `drive`, `trajectory` and
`profile` hold the world builder, the gripper, the arm's controller, its reference motions and the
recorded force profiles.
"""
