"""Reading and writing `SEG.json`: joint name -> its Segmentation entry, one file for all joints."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

from jointdep_core.segments import Segmentation, SegmentationError

__all__ = ['read_segmentations', 'write_segmentations']


def read_segmentations(path: str | Path) -> dict[str, Segmentation]:
    """Parse a `SEG.json` file; any problem raises SegmentationError naming the file (and the joint)."""
    try:
        data = json.loads(Path(path).read_text(encoding='utf-8'))
    except OSError as exc:
        raise SegmentationError(f'{path}: cannot read: {exc}') from exc
    except json.JSONDecodeError as exc:
        raise SegmentationError(f'{path}: not valid JSON: {exc}') from exc
    if not isinstance(data, Mapping):
        raise SegmentationError(f'{path}: expected a JSON object of joint name -> segmentation')
    result = {}
    for joint, entry in data.items():
        if not isinstance(entry, Mapping):
            raise SegmentationError(f'{path}: segmentation of {joint}: expected a JSON object')
        try:
            result[joint] = Segmentation.from_dict(joint, entry)
        except SegmentationError as exc:
            raise SegmentationError(f'{path}: {exc}') from exc
    return result


def write_segmentations(path: str | Path, segmentations: Mapping[str, Segmentation]) -> None:
    """Write `SEG.json` with one entry per joint."""
    text = json.dumps({joint: segmentation.to_dict() for joint, segmentation in segmentations.items()})
    try:
        Path(path).write_text(text + '\n', encoding='utf-8')
    except OSError as exc:
        raise SegmentationError(f'{path}: cannot write: {exc}') from exc
