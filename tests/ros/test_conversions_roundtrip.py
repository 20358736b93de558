"""conversions: observations and segmentations survive message round trips; bad messages are named."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jointdep_core.observations import Observation
from jointdep_core.segments import Segmentation
from jointdep_msgs.msg import JointSegmentation, LockingObservation
from jointdep_ros.conversions import (observation_from_msg, observation_to_msg, segmentation_from_msg,
                                      segmentation_to_msg)
from jointdep_ros.errors import ConversionError

KNOWN = ('drawer', 'key')


def test_observation_round_trip_keeps_every_field_and_the_order() -> None:
    obs = Observation(3, 'drawer', True, {'key': 1.25, 'drawer': 0.01}, 'sim', 'x1', 0.1, index=2)
    msg = observation_to_msg(obs)
    assert list(msg.names) == ['key', 'drawer'] and list(msg.positions) == [1.25, 0.01] and msg.index == 2
    back = observation_from_msg(msg, KNOWN)
    assert back == obs
    assert list(back.positions) == ['key', 'drawer']


def test_observation_stamp_is_set_when_given() -> None:
    from builtin_interfaces.msg import Time
    msg = observation_to_msg(Observation(0, 'key', False, {'key': 0.0, 'drawer': 0.0}), Time(sec=5, nanosec=7))
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (5, 7)


@pytest.mark.parametrize(('msg', 'match'), [
    (LockingObservation(joint='drawer', names=['drawer', 'key'], positions=[0.0]),
     r"observation of 'drawer': 2 names but 1 positions"),
    (LockingObservation(joint='door', names=['drawer', 'key'], positions=[0.0, 0.0]),
     r"unknown joint 'door'; known joints: drawer, key"),
    (LockingObservation(joint='drawer', names=['drawer'], positions=[0.0]),
     r"observation of 'drawer': no position for key"),
    (LockingObservation(joint='drawer', names=['drawer', 'drawer', 'key'], positions=[0.0, 0.0, 0.0]),
     r'a joint name appears twice'),
    (LockingObservation(joint='drawer', names=['drawer', 'key'], positions=[math.nan, 0.0]),
     r"observation of 'drawer': positions.drawer: expected a finite number, got nan"),
])
def test_bad_observation_messages_are_refused_with_the_reason(msg: LockingObservation, match: str) -> None:
    with pytest.raises(ConversionError, match=match):
        observation_from_msg(msg, KNOWN)


def test_observation_without_known_joints_accepts_any_names() -> None:
    msg = LockingObservation(step=1, joint='door', names=['door'], positions=[0.5], source='bag')
    assert observation_from_msg(msg) == Observation(1, 'door', False, {'door': 0.5}, 'bag')


def test_segmentation_round_trip_within_float32() -> None:
    rng = np.random.default_rng(4)
    seg = Segmentation('key', 0.0, math.pi, math.radians(1.0), rng.uniform(0.0, 1.0, 180), samples=321)
    msg = segmentation_to_msg(seg)
    assert len(msg.border_probability) == seg.bins and msg.samples == 321
    back = segmentation_from_msg(msg)
    assert (back.joint, back.lower, back.upper, back.bin_width, back.samples) == \
        (seg.joint, seg.lower, seg.upper, seg.bin_width, seg.samples)
    np.testing.assert_allclose(back.border_probability, seg.border_probability, rtol=1e-6, atol=1e-7)
    # the float32 value is what every subscriber sees, so a second round trip is exact
    np.testing.assert_array_equal(segmentation_from_msg(segmentation_to_msg(back)).border_probability,
                                  back.border_probability)


@pytest.mark.parametrize(('msg', 'match'), [
    (JointSegmentation(joint='key', lower=0.0, upper=1.0, bin_width=0.5, border_probability=[0.1]),
     r'segmentation of key: 1 border probabilities for 2 bins'),
    (JointSegmentation(joint='key', lower=0.0, upper=1.0, bin_width=0.5, border_probability=[0.1, 1.5]),
     r'segmentation of key: border probabilities must lie in \[0, 1\]'),
    (JointSegmentation(joint='key', lower=math.nan, upper=1.0, bin_width=0.5, border_probability=[0.1, 0.2]),
     r'segmentation of key: lower is not finite'),
    (JointSegmentation(joint='key', lower=1.0, upper=0.0, bin_width=0.5, border_probability=[0.1, 0.2]),
     r'need lower < upper'),
])
def test_bad_segmentation_messages_are_refused_with_the_reason(msg: JointSegmentation, match: str) -> None:
    with pytest.raises(ConversionError, match=match):
        segmentation_from_msg(msg)
