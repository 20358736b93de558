"""jointdep_sim: pybullet furniture with force feedback, and the fake PR2 node."""
