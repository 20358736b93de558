"""Motion-profile CSV reading and the `jointdep cpd` verb, end to end on a synthetic profile."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from jointdep_core.changepoint import MotionProfile, ProfileError, read_profile_csv, write_profile_csv
from jointdep_core.segments import Segmentation
from jointdep_ros.cli.main import main as jointdep


def _profile(samples: int = 600) -> MotionProfile:
    """Constant-speed motion over [0, 0.3] m whose force steps from 5 N to 12 N at 0.1025 m."""
    rng = np.random.default_rng(0)
    t = np.arange(samples) * 1e-3
    position = 0.3 * t / t[-1]
    velocity = np.full(samples, 0.3 / t[-1])
    force = np.where(position < 0.1025, 5.0, 12.0) + rng.normal(0.0, 0.3, samples)
    return MotionProfile(t=t, position=position, velocity=velocity, force=force)


def test_csv_round_trip_keeps_every_value(tmp_path: Path) -> None:
    profile = _profile()
    path = tmp_path / 'p.csv'
    write_profile_csv(path, profile)
    again = read_profile_csv(path)
    for name in ('t', 'position', 'velocity', 'force'):
        np.testing.assert_array_equal(getattr(again, name), getattr(profile, name))


def test_csv_columns_may_come_in_any_order_with_extras_and_non_finite_values(tmp_path: Path) -> None:
    path = tmp_path / 'p.csv'
    path.write_text('force,t,extra,velocity,position\n1.5,0.0,x,0.1,0.0\n\nnan,0.01,y,0.1,0.001\n')
    profile = read_profile_csv(path)
    np.testing.assert_array_equal(profile.t, [0.0, 0.01])
    assert profile.force[0] == 1.5 and np.isnan(profile.force[1])


@pytest.mark.parametrize(('text', 'match'), [
    ('', r'p.csv:1: header must name the columns t,position,velocity,force; missing t,position,velocity,force'),
    ('t,position,force\n0,0,0\n', r'p.csv:1: .*missing velocity'),
    ('t,position,velocity,force\n0,0,0,0\n0.1,0,0\n', r'p.csv:3: expected 4 fields, got 3'),
    ('t,position,velocity,force\n0,0,0,0\n\n0.1,0,abc,0\n', r"p.csv:4: column velocity: 'abc' is not a number"),
    ('t,position,velocity,force\n', r'p.csv: no data rows after the header'),
])
def test_bad_csv_is_reported_with_its_line(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / 'p.csv'
    path.write_text(text)
    with pytest.raises(ProfileError, match=match):
        read_profile_csv(path)


def test_missing_csv_file_is_reported(tmp_path: Path) -> None:
    with pytest.raises(ProfileError, match='Could not read motion profile .*nope.csv'):
        read_profile_csv(tmp_path / 'nope.csv')


def test_cpd_verb_prints_the_change_point_and_writes_seg_json_and_plot(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / 'drawer.csv'
    write_profile_csv(path, _profile())
    out_json, out_png = tmp_path / 'seg.json', tmp_path / 'cpd.png'
    status = jointdep(['cpd', str(path), '--json', str(out_json), '--plot', str(out_png), '--lower', '0',
                       '--upper', '0.3', '--bin-width', '0.005', '--prior', '0.01', '--per-sample'])
    assert status == 0
    printed = capsys.readouterr().out
    head, *lines = printed.splitlines()
    assert head.startswith('drawer: 599 moving intervals (0 non-finite samples, 0 still intervals left out), ')
    # The force steps inside one sampling interval, whose mean force is mixed: one or two adjacent starts.
    assert 1 <= len(lines) <= 2
    assert all(' bin=20 ' in line for line in lines)
    document = json.loads(out_json.read_text())
    seg = Segmentation.from_dict('drawer', document['drawer'])
    assert int(np.argmax(seg.border_probability)) == 20  # 0.1025 m in 5 mm bins
    assert seg.samples == 599
    assert out_png.stat().st_size > 10_000


def test_cpd_verb_reports_a_bad_row_and_fails(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / 'bad.csv'
    path.write_text('t,position,velocity,force\n0,0,0,0\n0.1,zero,0,0\n')
    assert jointdep(['cpd', str(path)]) == 1
    assert "bad.csv:3: column position: 'zero' is not a number" in capsys.readouterr().err


def test_cpd_verb_by_default_detects_per_bin_traversal_and_keeps_the_border_sharp(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / 'drawer.csv'
    write_profile_csv(path, _profile())
    out_json = tmp_path / 'seg.json'
    status = jointdep(['cpd', str(path), '--json', str(out_json), '--lower', '0', '--upper', '0.3',
                       '--bin-width', '0.005', '--prior', '0.01'])
    assert status == 0
    head, *lines = capsys.readouterr().out.splitlines()
    assert head.startswith('drawer: 60 bin traversals')  # one mean per 5 mm bin
    assert 1 <= len(lines) <= 2
    seg = Segmentation.from_dict('drawer', json.loads(out_json.read_text())['drawer'])
    border = seg.border_probability
    assert int(np.argmax(border)) in (19, 20)  # the step at 0.1025 m lies mid-bin 20
    assert border[19:21].sum() > 0.8           # per sample, 10 samples per bin would dilute it to ~0.1
    assert np.delete(border, [19, 20]).max() < 0.2
