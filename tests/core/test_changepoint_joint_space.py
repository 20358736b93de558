"""SegmentationBuilder (eq. 7): per-bin means over all samples of all motions, prior where none fell."""

from __future__ import annotations

import numpy as np
import pytest

from jointdep_core.changepoint import ChangePointError, SegmentationBuilder


def test_bin_value_is_the_mean_probability_of_its_samples_and_prior_elsewhere() -> None:
    builder = SegmentationBuilder('key', 0.0, 1.0, bin_width=0.25, prior=0.05)
    builder.add_motion(np.array([0.1, 0.2, 0.3, 0.6]), np.array([0.0, 0.5, 0.9, 0.2]))
    builder.add_motion(np.array([0.15, 0.55]), np.array([1.0, 0.4]))
    seg = builder.segmentation()
    np.testing.assert_allclose(seg.border_probability, [(0.0 + 0.5 + 1.0) / 3, 0.9, (0.2 + 0.4) / 2, 0.05])
    assert seg.samples == 6
    assert (seg.joint, seg.lower, seg.upper, seg.bin_width) == ('key', 0.0, 1.0, 0.25)


def test_splitting_a_motion_gives_exactly_the_same_segmentation() -> None:
    rng = np.random.default_rng(2)
    positions = np.sort(rng.uniform(-0.5, 0.5, 500))
    probability = rng.uniform(0.0, 1.0, 500)
    whole = SegmentationBuilder('j', -0.5, 0.5, bin_width=0.01, prior=0.1)
    whole.add_motion(positions, probability)
    parts = SegmentationBuilder('j', -0.5, 0.5, bin_width=0.01, prior=0.1)
    for chunk in (slice(300, None), slice(0, 120), slice(120, 300)):  # any order
        parts.add_motion(positions[chunk][::-1], probability[chunk][::-1])
    np.testing.assert_allclose(parts.segmentation().border_probability, whole.segmentation().border_probability,
                               rtol=1e-12)


def test_positions_outside_the_range_count_in_the_edge_bins() -> None:
    builder = SegmentationBuilder('j', 0.0, 1.0, bin_width=0.5, prior=0.0)
    builder.add_motion(np.array([-0.2, 1.3]), np.array([0.4, 0.8]))
    np.testing.assert_allclose(builder.segmentation().border_probability, [0.4, 0.8])


def test_segmentation_round_trips_through_the_seg_json_entry() -> None:
    builder = SegmentationBuilder('j', 0.0, 1.0, bin_width=0.1, prior=0.2)
    builder.add_motion(np.array([0.05]), np.array([0.7]))
    seg = builder.segmentation()
    again = type(seg).from_dict('j', seg.to_dict())
    np.testing.assert_array_equal(again.border_probability, seg.border_probability)
    assert again.samples == 1


@pytest.mark.parametrize(('positions', 'probability', 'match'), [
    (np.zeros(3), np.zeros(2), 'must be 1-D of one length'),
    (np.array([0.1, np.nan]), np.zeros(2), 'positions must be finite'),
    (np.array([0.1, 0.2]), np.array([0.5, 1.5]), r'must lie in \[0, 1\]'),
    (np.array([0.1, 0.2]), np.array([0.5, np.nan]), r'must lie in \[0, 1\]'),
])
def test_bad_motions_are_rejected(positions: np.ndarray, probability: np.ndarray, match: str) -> None:
    builder = SegmentationBuilder('j', 0.0, 1.0, bin_width=0.1, prior=0.0)
    with pytest.raises(ChangePointError, match=match):
        builder.add_motion(positions, probability)


def test_bad_layouts_are_rejected() -> None:
    with pytest.raises(ChangePointError, match='need lower < upper and bin_width > 0'):
        SegmentationBuilder('j', 1.0, 0.0, bin_width=0.1, prior=0.0)
    with pytest.raises(ChangePointError, match=r'prior border probability must lie in \[0, 1\], got 2'):
        SegmentationBuilder('j', 0.0, 1.0, bin_width=0.1, prior=2.0)
