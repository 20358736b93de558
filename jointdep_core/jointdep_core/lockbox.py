"""Random lockboxes: seeded boards of 4-12 bolts and sliders whose locks form chains, branching trees and AND-locks.

The lockbox literature's problems, drawn like the paper's random environments (Sec. IV-B) are: a
topology (who locks whom), a layout (where the joints sit, which the distance prior reads) and lock
windows (where a master frees its slave). Every world drawn is acyclic, so every joint can be opened
by first putting its masters, recursively, into their windows.

Names: `lockbox_SEED` (topology and layout mixed, 4-12 joints drawn from the seed), `lockbox_SEED_N`
(N joints), `lockbox_SEED_N_TOPOLOGY_LAYOUT` (e.g. `lockbox_3_10_chain_misleading`).
"""

from __future__ import annotations

import enum
import math
import re
from dataclasses import dataclass

import numpy as np

from jointdep_core.world_types import FeedbackRange, Joint, Lock, World, WorldError

__all__ = ['JOINTS_RANGE', 'Layout', 'LockboxSpec', 'Topology', 'lockbox', 'parse_lockbox_name']

JOINTS_RANGE = (4, 12)                   # joints of a lockbox, inclusive
BOARD = (0.80, 0.0, 0.75)                # centre of the board the joints sit on [m]
SPACING = (0.08, 0.11)                   # distance between neighbours in a row [m]
CLUSTER_SPACING = (0.05, 0.07)           # between joints of a cluster [m]
CLUSTER_GAP = 0.30                       # between cluster centres [m]
WINDOW_SHARE = (0.12, 0.2)               # a lock window's width as a share of its master's range
MIN_WINDOW = {'revolute': math.radians(15.0), 'prismatic': 0.02}
REVOLUTE_RANGES = (math.pi, 1.5 * math.pi)
PRISMATIC_RANGE = (0.12, 0.25)           # [m]
PRISMATIC_SHARE = 0.3                    # share of prismatic joints
FRICTION = {'revolute': (0.2, 0.7), 'prismatic': (3.0, 10.0)}     # base, detent [N m | N]
AND_SHARE = 0.25                         # share of the slaves (mixed topology) that get a second master
_LAYOUT_TRIES = 5000
_TAG = 0x10CB


class Topology(enum.Enum):
    """Who locks whom: one chain, a tree with branches, or a tree with AND-locks and independent distractors."""

    CHAIN = 'chain'
    TREE = 'tree'
    MIXED = 'mixed'


class Layout(enum.Enum):
    """Where the joints sit: in a row along the locking order, in clusters, in a row where no neighbour is a
    master (the distance prior points the wrong way), or one of these drawn from the seed."""

    ROW = 'row'
    CLUSTER = 'cluster'
    MISLEADING = 'misleading'
    MIXED = 'mixed'


@dataclass(frozen=True)
class LockboxSpec:
    """What a lockbox name stands for; `joints` None: drawn from the seed within JOINTS_RANGE."""

    seed: int
    joints: int | None = None
    topology: Topology = Topology.MIXED
    layout: Layout = Layout.MIXED

    def __post_init__(self) -> None:
        """Refuse seeds and joint counts the generator cannot use, naming them."""
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise WorldError(f'lockbox: seed: need a non-negative integer, got {self.seed!r}')
        low, high = JOINTS_RANGE
        if self.joints is not None and (isinstance(self.joints, bool) or not isinstance(self.joints, int)
                                        or not low <= self.joints <= high):
            raise WorldError(f'lockbox_{self.seed}: joints: need an integer from {low} to {high}, got {self.joints!r}')
        if self.joints is None and (self.topology, self.layout) != (Topology.MIXED, Layout.MIXED):
            raise WorldError(f'lockbox_{self.seed}: a topology or layout other than mixed needs a joint count')

    @property
    def name(self) -> str:
        """The shortest name that gives this lockbox back through `parse_lockbox_name`."""
        name = f'lockbox_{self.seed}'
        if self.joints is not None:
            name += f'_{self.joints}'
        if (self.topology, self.layout) != (Topology.MIXED, Layout.MIXED):
            name += f'_{self.topology.value}_{self.layout.value}'
        return name


_NAME = re.compile(r'lockbox_(\d+)(?:_(\d+)(?:_([a-z]+)_([a-z]+))?)?')


def parse_lockbox_name(text: str) -> LockboxSpec | None:
    """The spec of a lockbox name, None when `text` is not one; a malformed topology or layout is an error."""
    match = _NAME.fullmatch(text)
    if match is None:
        return None
    seed, joints, topology, layout = match.groups()
    try:
        return LockboxSpec(int(seed), None if joints is None else int(joints),
                           Topology(topology) if topology else Topology.MIXED,
                           Layout(layout) if layout else Layout.MIXED)
    except ValueError:
        raise WorldError(f'{text}: topology must be one of {", ".join(t.value for t in Topology)} and layout '
                         f'one of {", ".join(k.value for k in Layout)}') from None


def lockbox(spec: LockboxSpec) -> World:
    """The lockbox `spec` names: the same spec always gives the same world."""
    rng = np.random.default_rng(np.random.SeedSequence(
        [spec.seed, spec.joints or 0, list(Topology).index(spec.topology), list(Layout).index(spec.layout), _TAG]))
    count = spec.joints if spec.joints is not None else int(rng.integers(JOINTS_RANGE[0], JOINTS_RANGE[1] + 1))
    masters = _topology(spec.topology, count, rng)
    layout = spec.layout if spec.layout is not Layout.MIXED else [Layout.ROW, Layout.CLUSTER, Layout.MISLEADING][
        int(rng.integers(3))]
    positions = _layout(layout, masters, rng)
    types = ['prismatic' if rng.random() < PRISMATIC_SHARE else 'revolute' for _ in range(count)]
    spans = [(0.0, round(float(rng.uniform(*PRISMATIC_RANGE)), 4)) if kind == 'prismatic'
             else (0.0, round(float(REVOLUTE_RANGES[int(rng.integers(2))]), 4)) for kind in types]
    windows = _windows(masters, types, spans, spec.topology, rng)
    # the world's joint order is not the locking order: nothing may be learned from it
    order = rng.permutation(count)
    names = {int(node): f'j{rank}' for rank, node in enumerate(order)}
    joints = []
    for node in (int(n) for n in order):
        kind = types[node]
        base, detent = FRICTION[kind]
        bands = sorted({window for (master, _), window in windows.items() if master == node})
        joints.append(Joint(
            name=names[node], type=kind, lower=spans[node][0], upper=spans[node][1],
            position=positions[node], axis=(0.0, 0.0, 1.0) if kind == 'revolute' else (-1.0, 0.0, 0.0),
            object='lockbox', parent=None, friction=base,
            feedback=tuple(FeedbackRange(lower, upper, detent) for lower, upper in bands)))
    locks = tuple(Lock(names[slave], names[master], (windows[(master, slave)],))
                  for slave in range(count) for master in masters[slave])
    return World(spec.name, tuple(joints), locks)


def _topology(topology: Topology, count: int, rng: np.random.Generator) -> list[list[int]]:
    """Masters of every joint, in locking order (a master always comes before its slaves)."""
    if topology is Topology.CHAIN:
        return [[]] + [[node - 1] for node in range(1, count)]
    # distractors: the last joints, independent and locking nothing
    distractors = int(rng.integers(0, count // 4 + 1)) if topology is Topology.MIXED else 0
    core = count - distractors
    masters: list[list[int]] = [[] for _ in range(count)]
    slaves = [0] * count
    for node in range(1, core):
        if topology is Topology.TREE or rng.random() < 0.8:
            # half the time the newest joint (long chains), else any earlier one with room for a branch
            choices = [n for n in range(node) if slaves[n] < 3]
            master = node - 1 if rng.random() < 0.5 and slaves[node - 1] < 3 else int(rng.choice(choices))
            masters[node].append(master)
            slaves[master] += 1
    if topology is Topology.MIXED:
        candidates = [node for node in range(2, core) if masters[node]]
        for node in rng.permutation(candidates)[:max(1, round(AND_SHARE * len(candidates)))]:
            others = [n for n in range(int(node)) if n not in masters[int(node)] and slaves[n] < 3]
            if others:
                master = int(rng.choice(others))
                masters[int(node)].append(master)
                slaves[master] += 1
    return masters


def _windows(masters: list[list[int]], types: list[str], spans: list[tuple[float, float]], topology: Topology,
             rng: np.random.Generator) -> dict[tuple[int, int], tuple[float, float]]:
    """The free window on the master of every (master, slave) lock.

    At the master's upper limit, its lower limit (the slave free at the start) or mid-range; the
    locks of one master get windows that do not overlap, so a branch frees one slave at one end and
    another elsewhere. A chain's windows never hold the lower limit, so its bolts open one by one.
    """
    windows: dict[tuple[int, int], tuple[float, float]] = {}
    for master in range(len(masters)):
        slaves = [slave for slave in range(len(masters)) if master in masters[slave]]
        lower, upper = spans[master]
        span = upper - lower
        kinds = ['upper', 'mid', 'lower'] if topology is not Topology.CHAIN else ['upper', 'mid']
        kinds = [kinds[int(k)] for k in rng.permutation(len(kinds))]
        if len(slaves) > len(kinds):
            raise WorldError(f'lockbox: joint {master} locks {len(slaves)} joints, more than {len(kinds)}')
        for slave, kind in zip(slaves, kinds):
            width = max(MIN_WINDOW[types[master]], float(rng.uniform(*WINDOW_SHARE)) * span)
            if kind == 'upper':
                window = (upper - width, upper)
            elif kind == 'lower':
                window = (lower, lower + width)
            else:
                start = float(rng.uniform(lower + 0.35 * span, upper - 0.35 * span - width))
                window = (start, start + width)
            windows[(master, slave)] = (round(window[0], 4), round(window[1], 4))
    return windows


def _layout(layout: Layout, masters: list[list[int]], rng: np.random.Generator) -> list[tuple[float, float, float]]:
    """Positions of the joints on the board, by `layout` (see Layout)."""
    count = len(masters)
    if layout is Layout.CLUSTER:
        size = int(rng.integers(2, 5))
        groups = [list(range(start, min(start + size, count))) for start in range(0, count, size)]
        columns = math.ceil(math.sqrt(len(groups)))
        rows = math.ceil(len(groups) / columns)
        points: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * count
        for number, group in enumerate(groups):
            row, column = divmod(number, columns)
            centre = (BOARD[0] + CLUSTER_GAP * (row - 0.5 * (rows - 1)),
                      BOARD[1] + CLUSTER_GAP * (column - 0.5 * (columns - 1)))
            angle = float(rng.uniform(0.0, 2.0 * math.pi))
            radius = float(rng.uniform(*CLUSTER_SPACING)) / (2.0 * math.sin(math.pi / max(len(group), 2)))
            for k, node in enumerate(group):
                phase = angle + 2.0 * math.pi * k / len(group)
                points[node] = (round(centre[0] + radius * math.cos(phase), 4),
                                round(centre[1] + radius * math.sin(phase), 4), BOARD[2])
        return points
    if layout is Layout.MISLEADING:
        order = _misleading_order(masters, rng)
    else:
        # the locking order, with the independent joints that lock nothing at random places of it
        locking = [node for node in range(count) if masters[node] or any(node in m for m in masters) or node == 0]
        order = locking
        for node in (n for n in range(count) if n not in locking):
            order.insert(int(rng.integers(len(order) + 1)), node)
    gaps = rng.uniform(*SPACING, size=count - 1)
    along = np.concatenate([[0.0], np.cumsum(gaps)])
    along -= along[-1] / 2.0
    points = [(0.0, 0.0, 0.0)] * count
    for slot, node in enumerate(order):
        points[node] = (round(BOARD[0] + float(rng.uniform(-0.01, 0.01)), 4), round(BOARD[1] + float(along[slot]), 4),
                        BOARD[2])
    return points


def _misleading_order(masters: list[list[int]], rng: np.random.Generator) -> list[int]:
    """A row order in which as few joints as possible stand next to one of their masters (none when the
    topology allows it: a joint locking three others in a row of four always has a neighbour it locks)."""
    def adjacent(order: list[int]) -> int:
        return sum(left in masters[right] or right in masters[left] for left, right in zip(order, order[1:]))

    best = list(range(len(masters)))
    for _ in range(_LAYOUT_TRIES):
        if adjacent(best) == 0:
            break
        order = [int(n) for n in rng.permutation(len(masters))]
        if adjacent(order) < adjacent(best):
            best = order
    return best
