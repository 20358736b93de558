"""Motion profiles: the `t,position,velocity,force` time series of one joint, and its CSV file format."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from typing import TYPE_CHECKING
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from jointdep_core.changepoint.errors import ProfileError

if TYPE_CHECKING:
    from _csv import Reader

COLUMNS = ('t', 'position', 'velocity', 'force')


@dataclass(frozen=True)
class MotionProfile:
    """One motion of one joint: time (s), position (m | rad), velocity (m/s | rad/s), force along it (N | N m)."""

    t: NDArray[np.float64]
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    force: NDArray[np.float64]

    def __post_init__(self) -> None:
        """Make every column a 1-D float array, all of one length."""
        columns = {name: np.asarray(getattr(self, name), dtype=np.float64) for name in COLUMNS}
        shapes = {name: c.shape for name, c in columns.items()}
        if any(c.ndim != 1 for c in columns.values()) or len(set(shapes.values())) != 1:
            raise ProfileError(f'motion profile columns must be 1-D of one length, got {shapes}')
        for name, column in columns.items():
            object.__setattr__(self, name, column)


def read_profile_csv(path: Path | str) -> MotionProfile:
    """Read a CSV whose header names the columns t, position, velocity, force (any order, more allowed).

    Blank lines are skipped; NaN or infinite values are kept (virtual friction drops and counts
    them). A row with a missing field or a field that is not a number raises ProfileError naming
    the file, the line and the column.
    """
    path = Path(path)
    try:
        with path.open(newline='', encoding='utf-8') as stream:
            return _parse(path, csv.reader(stream))
    except OSError as exc:
        raise ProfileError(f'Could not read motion profile {path}: {exc}') from exc
    except (csv.Error, UnicodeDecodeError) as exc:
        raise ProfileError(f'{path}: not a CSV file: {exc}') from exc


def _parse(path: Path, reader: Reader) -> MotionProfile:
    header = next(reader, None)
    names = [name.strip() for name in header] if header else []
    missing = [name for name in COLUMNS if name not in names]
    if missing:
        raise ProfileError(f'{path}:1: header must name the columns {",".join(COLUMNS)}; missing {",".join(missing)}')
    index = [names.index(name) for name in COLUMNS]
    rows: list[list[float]] = []
    for row in reader:
        if not row or all(not field.strip() for field in row):
            continue
        if len(row) != len(names):
            raise ProfileError(f'{path}:{reader.line_num}: expected {len(names)} fields, got {len(row)}')
        values = []
        for name, k in zip(COLUMNS, index, strict=True):
            try:
                values.append(float(row[k]))
            except ValueError:
                raise ProfileError(f'{path}:{reader.line_num}: column {name}: {row[k]!r} is not a number') from None
        rows.append(values)
    if not rows:
        raise ProfileError(f'{path}: no data rows after the header')
    data = np.array(rows, dtype=np.float64)
    return MotionProfile(t=data[:, 0], position=data[:, 1], velocity=data[:, 2], force=data[:, 3])


def write_profile_csv(path: Path | str, profile: MotionProfile) -> None:
    """Write `profile` in the format `read_profile_csv` reads (full float precision)."""
    path = Path(path)
    columns = np.column_stack([getattr(profile, name) for name in COLUMNS])
    try:
        with path.open('w', newline='', encoding='utf-8') as stream:
            writer = csv.writer(stream)
            writer.writerow(COLUMNS)
            writer.writerows([repr(float(v)) for v in row] for row in columns)
    except OSError as exc:
        raise ProfileError(f'Could not write motion profile {path}: {exc}') from exc
