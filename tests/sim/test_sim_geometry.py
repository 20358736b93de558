"""The generated URDF puts every joint where the world says, and pybullet reports constraint forces as assumed."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import replace

import numpy as np
import pybullet
import pybullet_data
import pytest
from jointdep_core.world import World, load_world, parse_world, random_environment

from jointdep_sim.errors import SimulationError
from jointdep_sim.simulation import Simulation
from jointdep_sim.urdf import link_name, piece_urdf, pieces


def test_random_environment_becomes_one_piece_per_object_parents_first() -> None:
    world = random_environment(3)
    groups = pieces(world)
    assert len(groups) == 3
    assert sorted(name for piece in groups for name in piece.joints) == sorted(world.names)
    for piece in groups:
        for position, name in enumerate(piece.joints):
            parent = world.joint(name).parent
            assert parent is None or piece.joints.index(parent) < position


def test_urdf_links_sit_at_the_world_positions_and_axes() -> None:
    world = random_environment(5)
    with Simulation(world) as sim:
        for body in sim._bodies:  # the loaded bodies: checked through pybullet's own kinematics
            ET.fromstring(piece_urdf(world, body.piece))
            for name in body.piece.joints:
                joint = world.joint(name)
                index = body.index[name]
                state = pybullet.getLinkState(body.body, index, computeForwardKinematics=True,
                                              physicsClientId=body.client)
                np.testing.assert_allclose(state[4], joint.position, atol=1e-9)
                info = pybullet.getJointInfo(body.body, index, physicsClientId=body.client)
                assert info[12].decode() == link_name(name)
                np.testing.assert_allclose(info[13], joint.axis, atol=1e-9)
                assert info[8] == pytest.approx(0.0) and info[9] == pytest.approx(joint.upper - joint.lower)


def test_a_key_mounted_on_a_drawer_moves_with_it() -> None:
    sim = Simulation(load_world('pr2_cabinet'), configuration={'key': 1.45})
    assert sim.move({'drawer': 0.2}).reached
    body = sim._bodies[0]
    state = pybullet.getLinkState(body.body, body.index['key'], computeForwardKinematics=True,
                                  physicsClientId=body.client)
    np.testing.assert_allclose(state[4], [0.62 - sim.configuration()['drawer'], 0.0, 0.80], atol=1e-6)


def test_a_parent_cycle_is_an_error_naming_the_joints() -> None:
    world = parse_world({'name': 'loop', 'joints': {
        'a': {'type': 'revolute', 'lower': 0.0, 'upper': 1.0, 'position': [0, 0, 0]},
        'b': {'type': 'revolute', 'lower': 0.0, 'upper': 1.0, 'position': [0, 0, 1], 'parent': 'a'}}})
    looped = World(world.name, (replace(world.joints[0], parent='b'), world.joints[1]), ())
    with pytest.raises(SimulationError, match='cycle'):
        pieces(looped)


def test_constraint_force_is_world_frame_and_torque_is_parent_frame() -> None:
    """The pybullet convention hand.py relies on, with a gripper welded at a random orientation."""
    client = pybullet.connect(pybullet.DIRECT)
    try:
        gripper = pybullet.loadURDF(f'{pybullet_data.getDataPath()}/pr2_gripper.urdf', physicsClientId=client)
        orientation = pybullet.getQuaternionFromEuler([0.3, 0.7, 1.1])
        rotation = np.array(pybullet.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        pybullet.resetBasePositionAndOrientation(gripper, [0.1, 0.2, 0.3], orientation, physicsClientId=client)
        weld = pybullet.createConstraint(gripper, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                                         [0.1, 0.2, 0.3], childFrameOrientation=orientation,
                                         physicsClientId=client)
        for joint in range(pybullet.getNumJoints(gripper, physicsClientId=client)):
            pybullet.setJointMotorControl2(gripper, joint, pybullet.POSITION_CONTROL, 0.0, force=100.0,
                                           physicsClientId=client)
        force, torque = np.array([1.0, 2.0, 3.0]), np.array([0.3, -0.2, 0.5])
        for _ in range(300):
            centre = pybullet.getBasePositionAndOrientation(gripper, physicsClientId=client)[0]
            pybullet.applyExternalForce(gripper, -1, force.tolist(), centre, pybullet.WORLD_FRAME,
                                        physicsClientId=client)
            pybullet.applyExternalTorque(gripper, -1, torque.tolist(), pybullet.WORLD_FRAME,
                                         physicsClientId=client)
            pybullet.stepSimulation(physicsClientId=client)
        reading = np.array(pybullet.getConstraintState(weld, physicsClientId=client))
        np.testing.assert_allclose(reading[:3], -force, atol=1e-6)
        np.testing.assert_allclose(reading[3:], -(rotation.T @ torque), atol=1e-3)
    finally:
        pybullet.disconnect(client)
