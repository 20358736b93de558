"""Messages <-> core values: observations and segmentations, one place for every field mapping."""

from __future__ import annotations

import array
from collections.abc import Collection

import numpy as np
from builtin_interfaces.msg import Time

from jointdep_core.belief import Belief
from jointdep_core.observations import Observation, ObservationError
from jointdep_core.segments import Segmentation, SegmentationError
from jointdep_msgs.msg import DependencyBelief, JointDependency, JointSegmentation, LockingObservation
from jointdep_ros.errors import ConversionError

__all__ = ['belief_from_msg', 'belief_to_msg', 'observation_from_msg', 'observation_to_msg',
           'same_segmentation', 'segmentation_from_msg', 'segmentation_to_msg']


def observation_to_msg(observation: Observation, stamp: Time | None = None) -> LockingObservation:
    """The LockingObservation of a core observation; names and positions in the mapping's order."""
    msg = LockingObservation(step=observation.step, index=observation.index, joint=observation.joint,
                             locked=observation.locked,
                             names=list(observation.positions),
                             positions=[float(p) for p in observation.positions.values()],
                             source=observation.source, exploration=observation.exploration,
                             p_wrong=observation.p_wrong)
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def observation_from_msg(msg: LockingObservation, known: Collection[str] | None = None) -> Observation:
    """The core observation of a message.

    With `known` (the world's joint names) the observed joint must be one of them and the
    configuration must give a position for every one of them; other names are kept as they are.
    """
    names, positions = list(msg.names), list(msg.positions)
    if len(names) != len(positions):
        raise ConversionError(f'observation of {msg.joint!r}: {len(names)} names but {len(positions)} positions')
    if len(set(names)) != len(names):
        raise ConversionError(f'observation of {msg.joint!r}: a joint name appears twice in names')
    if known is not None:
        if msg.joint not in known:
            raise ConversionError(f'observation of unknown joint {msg.joint!r}; known joints: {", ".join(known)}')
        missing = [name for name in known if name not in names]
        if missing:
            raise ConversionError(f'observation of {msg.joint!r}: no position for {", ".join(missing)}')
    try:
        return Observation(int(msg.step), msg.joint, bool(msg.locked), dict(zip(names, positions)), msg.source,
                           msg.exploration, float(msg.p_wrong), int(msg.index))
    except ObservationError as exc:
        raise ConversionError(f'observation of {msg.joint!r}: {exc}') from exc


def segmentation_to_msg(segmentation: Segmentation, stamp: Time | None = None) -> JointSegmentation:
    """The JointSegmentation of a core segmentation (border probabilities exactly, as float64)."""
    msg = JointSegmentation(joint=segmentation.joint, lower=segmentation.lower, upper=segmentation.upper,
                            bin_width=segmentation.bin_width,
                            border_probability=array.array('d', segmentation.border_probability.tolist()),
                            samples=int(segmentation.samples))
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def same_segmentation(first: Segmentation | None, second: Segmentation | None) -> bool:
    """Whether two segmentations have the same joint, bins and border probabilities (None only equals None)."""
    if first is None or second is None:
        return first is second
    return first.same_borders(second)


def segmentation_from_msg(msg: JointSegmentation) -> Segmentation:
    """The core segmentation of a message; inconsistent bins or probabilities raise ConversionError."""
    try:
        return Segmentation(msg.joint, float(msg.lower), float(msg.upper), float(msg.bin_width),
                            np.asarray(msg.border_probability, dtype=np.float64), int(msg.samples))
    except SegmentationError as exc:
        raise ConversionError(str(exc)) from exc


def belief_to_msg(belief: Belief, stamp: Time | None = None) -> DependencyBelief:
    """The DependencyBelief of a core belief: per joint the other joints in world order, then independent."""
    entropies = belief.entropies()
    joints = []
    for index, (name, posterior) in enumerate(belief.posteriors().items()):
        joints.append(JointDependency(joint=name, candidates=list(posterior),
                                      probability=[float(p) for p in posterior.values()],
                                      entropy=float(entropies[index])))
    msg = DependencyBelief(observations=len(belief.observations), joints=joints,
                           entropy_sum=float(entropies.sum()))
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def belief_from_msg(msg: DependencyBelief) -> dict[str, dict[str, float]]:
    """joint -> {candidate: probability} of a belief message; mismatched lengths raise ConversionError."""
    result: dict[str, dict[str, float]] = {}
    for entry in msg.joints:
        if len(entry.candidates) != len(entry.probability):
            raise ConversionError(f'belief of {entry.joint!r}: {len(entry.candidates)} candidates but '
                                  f'{len(entry.probability)} probabilities')
        result[entry.joint] = {c: float(p) for c, p in zip(entry.candidates, entry.probability)}
    return result
