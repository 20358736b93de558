"""The RViz config and the Foxglove layout are installed and show only topics the graph publishes, as published."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_share_directory

from jointdep_msgs.msg import DependencyBelief, ExplorationAction
from jointdep_node import names
from jointdep_ros import belief_node
from jointdep_ros.markers import NAMESPACE

# What the graph publishes for a viewer, by the nodes' own constants, as a viewer in the root namespace sees them.
PUBLISHED = {f'/{names.BELIEF_MARKERS}': 'visualization_msgs/msg/MarkerArray',
             f'/{names.BELIEF}': 'jointdep_msgs/msg/DependencyBelief',
             f'/{names.ACTION}': 'jointdep_msgs/msg/ExplorationAction'}
FIELDS = {f'/{names.BELIEF}': DependencyBelief.get_fields_and_field_types(),
          f'/{names.ACTION}': ExplorationAction.get_fields_and_field_types()}


def _installed(name: str) -> Path:
    path = Path(get_package_share_directory('jointdep_ros')) / 'config' / name
    assert path.is_file(), f'{path} is not installed (setup.py data_files)'
    return path


def _rviz_displays(node: Any) -> Iterator[dict[str, Any]]:
    """Every display of an RViz config, groups opened."""
    for display in node:
        yield display
        yield from _rviz_displays(display.get('Displays', []))


def test_the_rviz_config_shows_the_latched_belief_markers_in_their_frame() -> None:
    config = yaml.safe_load(_installed('jointdep.rviz').read_text(encoding='utf-8'))
    manager = config['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == belief_node.PARAMETERS['marker_frame'].default
    displays = list(_rviz_displays(manager['Displays']))
    topics = {d['Topic']['Value']: d for d in displays if 'Topic' in d}
    assert set(topics) == {f'/{names.BELIEF_MARKERS}'}
    markers = topics[f'/{names.BELIEF_MARKERS}']
    assert markers['Class'] == 'rviz_default_plugins/MarkerArray' and markers['Enabled']
    # belief_node latches its markers: only a transient-local subscriber gets the current ones on joining
    assert markers['Topic']['Durability Policy'] == 'Transient Local'
    assert markers['Topic']['Reliability Policy'] == 'Reliable'
    assert markers['Namespaces'] == {NAMESPACE: True}


def _panels(layout: Any) -> Iterator[str]:
    """The panel ids of a Foxglove layout tree."""
    if isinstance(layout, str):
        yield layout
    else:
        yield from _panels(layout['first'])
        yield from _panels(layout['second'])


def test_the_foxglove_layout_shows_the_markers_the_belief_and_its_entropy_from_published_fields() -> None:
    layout = json.loads(_installed('jointdep.foxglove.json').read_text(encoding='utf-8'))
    panels = list(_panels(layout['layout']))
    assert sorted(panels) == sorted(layout['configById'])           # every panel placed, none missing
    used: set[str] = set()
    for panel, config in layout['configById'].items():
        kind = panel.split('!')[0]
        if kind == '3D':
            assert config['followTf'] == belief_node.PARAMETERS['marker_frame'].default
            used |= set(config['topics'])
        elif kind == 'RawMessages':
            assert config['topicPath'] in PUBLISHED, config['topicPath']
            used.add(config['topicPath'])
        elif kind == 'Plot':
            for path in config['paths']:
                topic, _, field = path['value'].partition('.')
                assert topic in FIELDS and field in FIELDS[topic], path['value']
                used.add(topic)
        else:
            raise AssertionError(f'unexpected panel {panel}')
    assert used == set(PUBLISHED)
    assert any(p['value'] == f'/{names.BELIEF}.entropy_sum' for c in layout['configById'].values()
               for p in c.get('paths', []))
