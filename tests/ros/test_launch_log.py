"""The launch file explores anew by default: belief_node's log is chosen per launch (run_logs.choose_log).

There is no `launch` package on these machines, so the file is read as source: the arguments it
declares and what belief_node's `log` parameter is computed from. choose_log itself is tested in
tests/core/test_observation_log_world.py.
"""

from __future__ import annotations

import ast
from pathlib import Path

LAUNCH = Path(__file__).resolve().parents[2] / 'jointdep_ros' / 'launch' / 'jointdep.launch.py'


def _tree() -> ast.Module:
    return ast.parse(LAUNCH.read_text(encoding='utf-8'))


def _declared() -> dict[str, str]:
    """Launch argument name -> default value, for the defaults written as constants."""
    found = {}
    for call in ast.walk(_tree()):
        if isinstance(call, ast.Call) and getattr(call.func, 'id', None) == 'DeclareLaunchArgument':
            default = next(k.value for k in call.keywords if k.arg == 'default_value')
            if isinstance(default, ast.Constant):
                found[ast.literal_eval(call.args[0])] = default.value
    return found


def test_the_log_argument_has_no_fixed_default_and_resume_is_declared() -> None:
    declared = _declared()
    assert declared['log'] == ''            # not one fixed file that every launch would continue
    assert declared['resume'] == 'false'


def test_belief_node_gets_the_log_the_launch_chose_from_log_and_resume() -> None:
    tree = _tree()
    assigned = {n.targets[0].id: n.value for n in ast.walk(tree)
                if isinstance(n, ast.Assign) and isinstance(n.targets[0], ast.Name)}
    belief = next(c for c in ast.walk(tree) if isinstance(c, ast.Call) and getattr(c.func, 'id', None) == 'Node'
                  and any(k.arg == 'executable' and ast.literal_eval(k.value) == 'belief_node' for k in c.keywords))
    parameters = next(k.value for k in belief.keywords if k.arg == 'parameters')
    value = next(v for d in parameters.elts if isinstance(d, ast.Dict)
                 for key, v in zip(d.keys, d.values) if ast.literal_eval(key) == 'log')
    assert isinstance(value, ast.Name) and value.id in assigned
    text = assigned[value.id]
    assert getattr(text.func, 'id', None) == '_text'
    chosen = text.args[0]
    assert getattr(chosen.func, 'id', None) == '_ChosenLog'
    assert [ast.literal_eval(a.args[0]) for a in chosen.args] == ['log', 'resume']
    chooser = next(n for n in ast.walk(tree) if isinstance(n, ast.ClassDef) and n.name == '_ChosenLog')
    assert any(isinstance(c, ast.Call) and getattr(c.func, 'id', None) == 'choose_log' for c in ast.walk(chooser))
