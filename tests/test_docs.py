"""README.md and docs/ say what the code does: generated tables current, commands that parse, links that resolve."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.util
import io
import re
import shlex
import sys
from pathlib import Path
from types import ModuleType

import pytest

from jointdep_ros.cli.main import VERBS

REPO = Path(__file__).resolve().parents[1]
README = REPO / 'README.md'
PAGES = [README, *sorted((REPO / 'docs').glob('*.md'))]
README_MAX_LINES = 300
_FENCE = re.compile(r'^```[^\n]*\n(.*?)^```', re.S | re.M)
_INLINE = re.compile(r'`(jointdep [^`]+)`')
_LINK = re.compile(r'\[[^\]]*\]\(([^)\s]+)\)')
_OPTION = re.compile(r'(?<![\w-])--[a-z][a-z0-9-]*')


def _tool() -> ModuleType:
    """tools/docs_tables.py, which is not a package."""
    spec = importlib.util.spec_from_file_location('docs_tables', REPO / 'tools' / 'docs_tables.py')
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules['docs_tables'] = module
    spec.loader.exec_module(module)
    return module


def _parser(verb: str) -> argparse.ArgumentParser:
    """The parser `jointdep VERB` builds."""
    module_name, text = VERBS[verb]
    parser = argparse.ArgumentParser(prog=f'jointdep {verb}', description=text)
    importlib.import_module(module_name).add_arguments(parser)
    return parser


def _parse(words: list[str]) -> str:
    """argparse's complaint about `jointdep WORDS`, or '' when they parse."""
    if words in (['--help'], ['-h']):
        return ''
    if not words or words[0] not in VERBS:
        return f'unknown verb in {words}'
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            _parser(words[0]).parse_args(words[1:])
        except SystemExit as exc:
            return err.getvalue().strip() or f'exit {exc.code}'
    return ''


def _help(words: list[str]) -> str:
    """What `jointdep WORDS --help` prints (WORDS: the verb, perhaps a subcommand)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        with contextlib.suppress(SystemExit):
            _parser(words[0]).parse_args([*words[1:], '--help'])
    return out.getvalue()


_SHELL_OPERATORS = {'>', '>>', '<', '|', '&&', '||', ';', '2>', '&'}


def _code_lines(text: str) -> list[list[str]]:
    """The lines of the fenced code blocks, continuation lines joined, comments and prompts removed."""
    lines = []
    for block in _FENCE.findall(text):
        for line in block.replace('\\\n', ' ').splitlines():
            words = shlex.split(line, comments=True) if line.strip() else []
            # a shell redirection or pipe ends the command the program parses
            cut = next((index for index, word in enumerate(words) if word in _SHELL_OPERATORS), len(words))
            if words[:cut]:
                lines.append(words[:cut])
    return lines


def _documented(program: str) -> list[tuple[str, list[str]]]:
    """(page, words after the program) of every command line of `program` in a code block of the pages."""
    return [(page.name, words[1:]) for page in PAGES for words in _code_lines(page.read_text())
            if words[0] == program]


def test_generated_tables_match_the_code() -> None:
    assert _tool().stale_pages() == [], 'run python tools/docs_tables.py'


def test_every_node_executable_has_a_parameter_table() -> None:
    scripts = re.findall(r"'([\w-]+) = jointdep_ros\.", (REPO / 'jointdep_ros' / 'setup.py').read_text())
    nodes = {name for name in scripts if name != 'jointdep'} | {'fake_pr2'}
    assert set(_tool().NODES) == nodes


def test_launch_table_lists_every_argument_with_its_default() -> None:
    page = (REPO / 'docs' / 'launch.md').read_text()
    arguments = _tool().launch_arguments()
    assert {name for name, _, _ in arguments} >= {'world', 'sim', 'robot', 'oracle', 'log'}
    for name, default, _ in arguments:
        shown = default or "''"
        assert f'| `{name}` | `{shown}` |' in page, name


def test_readme_is_short_and_keeps_the_test_command() -> None:
    text = README.read_text()
    assert len(text.splitlines()) <= README_MAX_LINES
    assert 'make test' in text and 'make setup' in text and 'make demo' in text
    assert not re.search(r'\b[0-9a-f]{7,40}\b', text), 'commit hashes belong in git log'


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_relative_links_point_at_existing_files_and_headings(page: Path) -> None:
    for target in _LINK.findall(page.read_text()):
        if re.match(r'[a-z]+:', target):
            continue
        path_text, _, anchor = target.partition('#')
        path = (page.parent / path_text).resolve() if path_text else page
        assert path.exists(), f'{page.name}: {target}'
        if anchor and path.suffix == '.md':
            headings = re.findall(r'^#+ (.+)$', path.read_text(), re.M)
            slugs = {re.sub(r'[^\w\- ]', '', h.strip().lower()).replace(' ', '-') for h in headings}
            assert anchor in slugs, f'{page.name}: {target} (headings: {sorted(slugs)})'


def test_documented_jointdep_command_lines_parse() -> None:
    commands = _documented('jointdep')
    assert len(commands) >= 10
    problems = [f'{page}: jointdep {" ".join(words)}: {problem}'
                for page, words in commands if (problem := _parse(words))]
    assert problems == []


def test_options_named_in_the_text_are_options_of_their_verb() -> None:
    problems = []
    for page in PAGES:
        for span in _INLINE.findall(page.read_text()):
            words = span.split()[1:]
            if not words or words[0].isupper() or words[0].startswith('-'):   # `jointdep --help`, `jointdep VERB`
                continue
            if words[0] not in VERBS:
                problems.append(f'{page.name}: `{span}`: no such verb')
                continue
            text = _help(words[:2]) if len(words) > 1 and not words[1].startswith('-') else ''
            text = text if 'usage:' in text else _help(words[:1])
            problems += [f'{page.name}: `{span}`: {option}' for option in _OPTION.findall(span)
                         if option not in text]
    assert problems == []


def test_documented_launch_arguments_exist() -> None:
    names = {name for name, _, _ in _tool().launch_arguments()}
    used = {word.split(':=')[0] for _, words in _documented('ros2') if words[:1] == ['launch']
            for word in words[3:words.index('--ros-args') if '--ros-args' in words else None] if ':=' in word}
    assert used and used <= names, used - names


def test_documented_ros2_run_executables_exist() -> None:
    scripts = set(re.findall(r"'([\w-]+) = jointdep_\w+\.", (REPO / 'jointdep_ros' / 'setup.py').read_text()
                             + (REPO / 'jointdep_sim' / 'setup.py').read_text()))
    runs = [words[2] for _, words in _documented('ros2') if words[:1] == ['run']]
    assert runs and set(runs) <= scripts, set(runs) - scripts
