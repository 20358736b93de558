"""docs/world-format.md against the loader: every accepted key documented, the examples as the page says."""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import pytest
import yaml

from jointdep_core.belief import PRISMATIC_BIN_WIDTH, REVOLUTE_BIN_WIDTH
from jointdep_core.segments import bin_count
from jointdep_core.world import World, WorldError, load_world, parse_world, world_to_dict
from jointdep_core.world_io import MAX_DEPTH, MAX_FILE_BYTES, WORLD_KEYS
from jointdep_core.world_types import (
    MAX_COORDINATE, MAX_FEEDBACK_RANGES, MAX_FREE_RANGES, MAX_FRICTION, MAX_JOINTS, MAX_LOCKS, MAX_NAME_LENGTH,
    MAX_SPAN,
)

PAGE = Path(__file__).resolve().parents[2] / 'docs' / 'world-format.md'
TEXT = PAGE.read_text(encoding='utf-8')


def blocks(kind: str) -> dict[str, str]:
    """The fenced block after each `<!-- kind: NAME -->` marker of the page, by NAME."""
    found = re.findall(rf'<!-- {kind}: (\S+) -->\n```\w*\n(.*?)```', TEXT, re.S)
    assert found, f'no <!-- {kind}: ... --> block in {PAGE.name}'
    return dict(found)


def example(name: str, tmp_path: Path) -> World:
    """The page's example `name`, loaded from a file as a user would, and equal to parse_world of its YAML."""
    text = blocks('example')[name]
    path = tmp_path / f'{name}.yaml'
    path.write_text(text, encoding='utf-8')
    world = load_world(path)
    assert parse_world(yaml.safe_load(text), name) == world
    return world


def documented_keys(section: str) -> list[str]:
    """First-column keys of the table after `<!-- keys: section -->`."""
    match = re.search(rf'<!-- keys: {re.escape(section)} -->\n((?:\|.*\n)+)', TEXT)
    assert match, f'{PAGE.name} has no key table for {section}'
    rows = match.group(1).splitlines()[2:]   # below the header and the |---| line
    return [re.fullmatch(r'\| `([^`]+)` \|.*', row).group(1) for row in rows]   # type: ignore[union-attr]


@pytest.mark.parametrize('section', list(WORLD_KEYS))
def test_every_key_the_loader_accepts_is_documented_and_nothing_else(section: str) -> None:
    assert documented_keys(section) == list(WORLD_KEYS[section])


def test_every_key_table_of_the_page_is_a_section_of_the_loader() -> None:
    assert set(re.findall(r'<!-- keys: (\S+) -->', TEXT)) == set(WORLD_KEYS)


def test_the_examples_load_and_have_the_ground_truth_the_page_prints(tmp_path: Path) -> None:
    truths = blocks('truth')
    assert {'cabinet', 'lockbox'} <= set(truths)
    for name, printed in truths.items():
        world = example(name, tmp_path)
        lines = re.findall(r'^#   (\S+) <- (\S+)$', printed, re.M)
        assert lines == list(world.truth_labels().items())


def test_the_cabinet_example_is_a_drawer_locked_by_a_key_with_a_detent_at_its_window(tmp_path: Path) -> None:
    world = example('cabinet', tmp_path)
    drawer, key = world.joint('drawer'), world.joint('key')
    assert (drawer.type, key.type, key.parent) == ('prismatic', 'revolute', 'drawer')
    (lock,) = world.locks
    assert (lock.slave, lock.master) == ('drawer', 'key')
    ((low, high),) = lock.free_when
    assert (low, high) == (key.feedback[0].lower, key.feedback[0].upper) and key.feedback[0].friction > key.friction


def test_the_lockbox_example_is_a_chain_of_bolts_with_a_detent_at_every_window(tmp_path: Path) -> None:
    world = example('lockbox', tmp_path)
    assert 3 <= len(world.joints) <= 4 and 'Four bolts' in TEXT
    assert [(lock.slave, lock.master) for lock in world.locks] == list(zip(world.names[1:], world.names[:-1]))
    for lock in world.locks:
        master = world.joint(lock.master)
        ((low, high),) = lock.free_when
        assert any((band.lower, band.upper) == (low, high) and band.friction > master.friction
                   for band in master.feedback)
    opened = {name: 0.0 for name in world.names}
    for name in world.names:
        assert [world.is_locked(other, opened) for other in world.names] == [
            other != name and world.names.index(other) > world.names.index(name) for other in world.names]
        opened[name] = 2.8   # 160 degrees, inside every window


def test_the_cycle_examples_open_and_never_open_as_the_page_says(tmp_path: Path) -> None:
    world = example('cycle_that_opens', tmp_path)
    assert world.truth_labels() == {'drawer': 'key', 'key': 'drawer'}
    data = world_to_dict(world)
    assert '[[0.10, 0.35]]' in TEXT
    data['locks'][1]['free_when'] = [[0.10, 0.35]]
    message = blocks('refused')['cycle_that_never_opens'].strip()
    source, problem = message.split(': ', 1)
    with pytest.raises(WorldError, match=f'^{re.escape(source)}: {re.escape(problem)}$'):
        parse_world(data, source)


def test_the_error_examples_are_what_the_loader_says(tmp_path: Path) -> None:
    def cabinet(edit: Any) -> dict[str, Any]:
        data = copy.deepcopy(world_to_dict(load_world('pr2_cabinet')))
        edit(data)
        return data
    edits = [lambda d: d['joints']['key'].update(lower=4.0), lambda d: d['joints']['drawer'].update(frction=1.0),
             lambda d: d['joints']['drawer'].update(upper=1000.0),
             lambda d: d['locks'][0].update(free_when=[[3.0, 3.5]])]
    path = tmp_path / 'my_cabinet.yaml'
    said = []
    for edit in edits:
        path.write_text(yaml.safe_dump(cabinet(edit)), encoding='utf-8')
        with pytest.raises(WorldError) as error:
            load_world(path)
        said.append(str(error.value))
    path.write_bytes(b'\x89PNG\r\n\x1a\n')
    with pytest.raises(WorldError) as error:
        load_world(path)
    said.append(str(error.value))
    section = TEXT[TEXT.index('## Errors'):TEXT.index('## Example: a cabinet')]
    shown = re.search(r'```text\n(.*?)```', section, re.S).group(1).splitlines()   # type: ignore[union-attr]
    assert shown == [line.replace(f'{tmp_path}/', '') for line in said]


def test_the_bounds_table_states_the_bounds_the_loader_applies() -> None:
    table = TEXT[TEXT.index('<!-- bounds -->'):TEXT.index('## Errors')]
    revolute_bins = bin_count(0.0, MAX_SPAN['revolute'], REVOLUTE_BIN_WIDTH)
    prismatic_bins = bin_count(0.0, MAX_SPAN['prismatic'], PRISMATIC_BIN_WIDTH)
    for row in (f'| joints per world | 1 to {MAX_JOINTS} |', f'| locks per world | {MAX_LOCKS} ',
                f'| feedback ranges per joint | {MAX_FEEDBACK_RANGES} |',
                f'| `free_when` ranges per lock | 1 to {MAX_FREE_RANGES} |',
                f'within {MAX_SPAN["revolute"]:.4f} rad (4 turns): at most {revolute_bins:,} bins of 1 degree',
                f'within {MAX_SPAN["prismatic"]:g} m: at most {prismatic_bins:,} bins of 5 mm',
                f'| within {MAX_COORDINATE:g} m |', f'| 0 to {MAX_FRICTION:g} N or N m |',
                f'| 1 to {MAX_NAME_LENGTH} printable characters |',
                f'at most {MAX_FILE_BYTES} bytes', f'nested at most {MAX_DEPTH} levels deep'):
        assert row in table, row
