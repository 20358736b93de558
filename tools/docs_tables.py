"""Write the generated tables of docs/nodes.md and docs/launch.md from the code that declares them.

docs/nodes.md gets one parameter table per node, built from the node module's `PARAMETERS` (the
same `Spec`s the node declares: default, description, read-only); docs/launch.md gets the table of
the launch file's `DeclareLaunchArgument`s, read from jointdep_ros/launch/jointdep.launch.py with
`ast` (the `launch` package is not needed). Only the text between a table's markers is replaced;
everything else on the page is written by hand. tests/test_docs.py fails when a page is stale.

    python tools/docs_tables.py           # rewrite the tables
    python tools/docs_tables.py --check   # exit 1, naming the stale pages, when a table differs
"""

from __future__ import annotations

import argparse
import ast
import importlib
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
NODES_PAGE = REPO / 'docs' / 'nodes.md'
LAUNCH_PAGE = REPO / 'docs' / 'launch.md'
LAUNCH_FILE = REPO / 'jointdep_ros' / 'launch' / 'jointdep.launch.py'

# executable -> module declaring its PARAMETERS, in the order the page describes them
NODES: dict[str, str] = {
    'fake_pr2': 'jointdep_sim.fake_pr2',
    'cpd_node': 'jointdep_ros.cpd_node',
    'belief_node': 'jointdep_ros.belief_node',
    'maxce_node': 'jointdep_ros.maxce_node',
    'oracle_node': 'jointdep_ros.oracle_node',
    'human_mover': 'jointdep_ros.human_mover',
    'proprioception_node': 'jointdep_ros.proprioception_node',
    'arm_mover': 'jointdep_ros.arm_mover',
}
LAUNCH_TABLE = 'launch-arguments'

_UNIT = re.compile(r'\[([^\]\d(][^\]]*)\]')       # "[N m]", "[rad/s or m/s]", "[s of ROS time]"; not "[0, 0.5)"
_SECONDS = re.compile(r'\bseconds\b')


class DocsError(Exception):
    """A page lacks a table's markers, or the launch file holds an argument this tool cannot read."""


def begin_marker(table: str) -> str:
    """The line that opens a generated table."""
    return f'<!-- BEGIN GENERATED {table} (tools/docs_tables.py; edit the code, not this table) -->'


def end_marker(table: str) -> str:
    """The line that closes a generated table."""
    return f'<!-- END GENERATED {table} -->'


def format_value(value: Any) -> str:
    """A default as a user writes it on the command line or in a parameter file."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        text = repr(value)
        return text if len(text) <= 10 else f'{value:.6g}'
    if isinstance(value, str):
        return f"'{value}'"
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(format_value(v) for v in value) + ']'
    return str(value)


def unit_of(description: str) -> str:
    """The unit a description states: its first bracketed unit, else seconds if it speaks of them, else none."""
    match = _UNIT.search(description)
    if match:
        return match.group(1)
    return 's' if _SECONDS.search(description) else ''


def _cell(text: str) -> str:
    """Table cell text: pipes escaped, never empty."""
    return text.replace('|', '\\|') or '—'


def parameter_table(module_name: str) -> str:
    """The Markdown table of one node module's PARAMETERS."""
    specs = importlib.import_module(module_name).PARAMETERS
    rows = ['| parameter | default | unit | read-only | description |', '|---|---|---|---|---|']
    for name, spec in specs.items():
        rows.append(f'| `{name}` | `{_cell(format_value(spec.default))}` | {_cell(unit_of(spec.description))} | '
                    f'{"yes" if spec.read_only else "no"} | {_cell(spec.description)} |')
    return '\n'.join(rows)


def _launch_value(node: ast.expr) -> Any:
    """A literal, or `str(Robot.NAME)` (the robot enum's value), from the launch file's source."""
    try:
        return ast.literal_eval(node)
    except ValueError:
        pass
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == 'str'
            and len(node.args) == 1 and isinstance(node.args[0], ast.Attribute)
            and isinstance(node.args[0].value, ast.Name) and node.args[0].value.id == 'Robot'):
        from jointdep_ros.robots import Robot
        return str(Robot[node.args[0].attr])
    raise DocsError(f'{LAUNCH_FILE.name}:{node.lineno}: cannot read the value {ast.unparse(node)!r}')


def launch_arguments(path: Path = LAUNCH_FILE) -> list[tuple[str, str, str]]:
    """(name, default, description) of every DeclareLaunchArgument in the launch file, in its order."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == 'DeclareLaunchArgument':
            keywords = {k.arg: k.value for k in node.keywords}
            name = _launch_value(node.args[0])
            default = _launch_value(keywords['default_value']) if 'default_value' in keywords else ''
            description = _launch_value(keywords['description']) if 'description' in keywords else ''
            found.append((node.lineno, name, default, description))
    return [(name, default, description) for _, name, default, description in sorted(found)]


def launch_table(path: Path = LAUNCH_FILE) -> str:
    """The Markdown table of the launch file's arguments."""
    rows = ['| argument | default | description |', '|---|---|---|']
    rows += [f'| `{name}` | `{default or format_value("")}` | {_cell(description)} |'
             for name, default, description in launch_arguments(path)]
    return '\n'.join(rows)


def fill(page: str, table: str, content: str) -> str:
    """`page` with the text between `table`'s markers replaced by `content`."""
    begin, end = begin_marker(table), end_marker(table)
    start, stop = page.find(begin), page.find(end)
    if start < 0 or stop < start:
        raise DocsError(f'the page has no markers for {table}: add the lines\n{begin}\n{end}')
    return page[:start + len(begin)] + '\n' + content + '\n' + page[stop:]


def pages() -> dict[Path, Callable[[str], str]]:
    """Each generated page and the function that fills its tables."""
    def nodes(page: str) -> str:
        for executable, module in NODES.items():
            page = fill(page, f'parameters {executable}', parameter_table(module))
        return page

    return {NODES_PAGE: nodes, LAUNCH_PAGE: lambda page: fill(page, LAUNCH_TABLE, launch_table())}


def stale_pages() -> list[Path]:
    """The pages whose generated tables differ from the code."""
    return [path for path, render in pages().items() if render(path.read_text()) != path.read_text()]


def main(argv: list[str] | None = None) -> int:
    """Rewrite the tables, or with --check report the stale pages (exit 1)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--check', action='store_true', help='only report pages whose tables are stale')
    args = parser.parse_args(argv)
    try:
        if args.check:
            stale = stale_pages()
            for path in stale:
                print(f'{path.relative_to(REPO)} is stale: run python tools/docs_tables.py', file=sys.stderr)
            return 1 if stale else 0
        for path, render in pages().items():
            path.write_text(render(path.read_text()))
    except DocsError as exc:
        print(f'docs_tables: {exc}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
