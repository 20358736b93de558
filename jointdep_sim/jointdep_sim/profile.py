"""A joint's recorded force profile: the `t,position,velocity,force` time series of a sweep, and its CSV."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

__all__ = ['CSV_HEADER', 'Profile']

CSV_HEADER = 't,position,velocity,force'


@dataclass(frozen=True, eq=False)
class Profile:
    """Samples of one joint while it was driven: time [s], position [rad | m], velocity, force [N m | N].

    `force` is the measured wrist wrench projected on the joint's motion: the torque about the
    joint axis (revolute) or the force along it (prismatic) that the hand applied to the part.
    `reached` is False when some leg of the motion did not reach its target (a locked joint).
    """

    joint: str
    t: NDArray[np.float64]
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    force: NDArray[np.float64]
    reached: bool

    def __len__(self) -> int:
        """Number of samples."""
        return int(self.t.shape[0])

    def csv_text(self) -> str:
        """The profile as CSV text with the header `t,position,velocity,force`."""
        rows = np.column_stack([self.t, self.position, self.velocity, self.force])
        lines = [CSV_HEADER] + [','.join(f'{value:.9g}' for value in row) for row in rows.tolist()]
        return '\n'.join(lines) + '\n'

    def to_csv(self, path: str | Path) -> Path:
        """Write the CSV to `path` (the change-point tools read it); returns the path."""
        target = Path(path)
        target.write_text(self.csv_text(), encoding='utf-8')
        return target
