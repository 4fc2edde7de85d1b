# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Every log message is a whole sentence (issue 32): a test reads them all.

The messages are found in the source (AST): the calls of a ROS logger's debug / info / warning
/ warn / error / fatal (``get_logger()``), of the log callables handed around (``log``,
``self._log``, ``warn``, ``warnings.warn``...), the detail and the action of every problem
report (``report(topic, kind, detail, action)``: ProblemLog writes ``topic: detail; action``)
and the ``print`` calls under mmdff_ros/ros/ (the entry points). A message is read as a
template: the literal parts of f-strings and concatenations, ``{}`` for each value, module
constants and the returned strings of the package's own functions (``_start_line``) followed.

The rule, checkable: a message is not empty, its brackets are balanced, and it does not stop
half-way: it does not end with ':' ',' ';' '(' '[' '-' or with a word that needs a
continuation (a conjunction, preposition, article or auxiliary: 'and', 'to', 'the', 'are'...).
A message ending in a value (``{}``) ends with what the value says.
"""
import ast
from pathlib import Path
import re

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'mmdff_ros'
LOGGER_METHODS = {'debug', 'info', 'warning', 'warn', 'error', 'fatal'}
LOG_CALLABLES = {'log', '_log', '_info', '_warn', 'warn', 'info', 'warning'}  # one message
REPORTS = {'report', '_report', 'warn'}   # (topic, kind, detail, action)
VALUE = '{}'
OPEN_ENDINGS = (':', ',', ';', '(', '[', '-', '+', '=')
DANGLING = {
    'and', 'or', 'nor', 'but', 'so', 'if', 'when', 'while', 'because', 'than', 'as', 'that',
    'which', 'whose', 'where', 'the', 'a', 'an', 'its', 'their', 'to', 'of', 'in', 'on', 'at',
    'for', 'with', 'by', 'from', 'into', 'onto', 'per', 'via', 'over', 'under', 'between',
    'is', 'are', 'was', 'were', 'be', 'been', 'has', 'have', 'had', 'not', 'no', 'every'}


def sentence_problem(message: str):
    """Return why ``message`` (a template, ``{}`` for values) is no whole sentence, else None."""
    text = message.strip()
    if not text.replace(VALUE, '').strip(' .:;,'):
        return 'it says nothing of its own'
    for opening, closing in ('()', '[]'):
        if text.count(opening) != text.count(closing):
            return f'unbalanced {opening}{closing}'
    if text.endswith(VALUE):
        return None
    if text.endswith(OPEN_ENDINGS):
        return f'it ends with {text[-1]!r}'
    last = text.split()[-1].rstrip('.!?')
    if last.lower() in DANGLING:
        return f'it ends with {last!r}, which needs a continuation'
    return None


class _Templates:
    """Reads a message expression as templates (literal text, ``{}`` for values)."""

    LIMIT = 16   # templates per expression (the branches of conditionals multiply)

    def __init__(self, constants: dict, functions: dict):
        self.constants, self.functions = constants, functions

    def read(self, node, local: dict, depth: int = 0) -> list[str]:
        if isinstance(node, ast.Constant):
            return [node.value] if isinstance(node.value, str) else [VALUE]
        if isinstance(node, ast.JoinedStr):
            return [''.join(v.value if isinstance(v, ast.Constant) else VALUE
                            for v in node.values)]
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
            return [a + b for a in self.read(node.left, local, depth)
                    for b in self.read(node.right, local, depth)][:self.LIMIT]
        if isinstance(node, ast.IfExp):
            return (self.read(node.body, local, depth)
                    + self.read(node.orelse, local, depth))[:self.LIMIT]
        if isinstance(node, ast.Name):
            found = local.get(node.id, self.constants.get(node.id))
            return self.read(found, local, depth) if found is not None else [VALUE]
        if isinstance(node, ast.Call) and depth < 3:
            name = getattr(node.func, 'id', getattr(node.func, 'attr', None))
            defs = self.functions.get(name, [])
            if len(defs) == 1:   # the package's own function: what it returns
                return [t for ret in ast.walk(defs[0])
                        if isinstance(ret, ast.Return) and ret.value is not None
                        for t in self.read(ret.value, _locals(defs[0]), depth + 1)]
        return [VALUE]


def _locals(function) -> dict:
    """Map the names assigned exactly once in ``function`` to their value."""
    seen: dict = {}
    for node in ast.walk(function):
        if isinstance(node, ast.Assign) and len(node.targets) == 1 \
                and isinstance(node.targets[0], ast.Name):
            name = node.targets[0].id
            seen[name] = None if name in seen else node.value
    return {k: v for k, v in seen.items() if v is not None}


def _message_args(call: ast.Call, under_ros: bool) -> list:
    """Return the argument expressions of ``call`` that are messages (none if it logs none)."""
    func, args = call.func, call.args
    name = getattr(func, 'id', getattr(func, 'attr', None))
    receiver = func.value if isinstance(func, ast.Attribute) else None
    if name in REPORTS and len(args) == 4:
        return args[2:]   # detail, action
    if name in LOGGER_METHODS and isinstance(receiver, ast.Call):   # get_logger().info(...)
        maker = receiver.func
        return args[:1] if getattr(maker, 'attr', getattr(maker, 'id', '')) == 'get_logger' \
            else []
    if name == 'warn' and getattr(receiver, 'id', '') == 'warnings':
        return args[:1]
    if name in LOG_CALLABLES and len(args) == 1:   # log(...), self._log(...), warn = ...warn
        return args
    if under_ros and name == 'print' and receiver is None:
        return args[:1]
    return []


def _index(sources: dict) -> tuple[dict, dict]:
    """Return the module-level constants of ``sources`` and their functions by name."""
    constants, functions = {}, {}
    for source in sources.values():
        tree = ast.parse(source)
        for node in tree.body:
            if isinstance(node, ast.Assign) and len(node.targets) == 1 \
                    and isinstance(node.targets[0], ast.Name):
                constants[node.targets[0].id] = node.value
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                functions.setdefault(node.name, []).append(node)
    return constants, functions


def collect_messages(sources: dict) -> list[tuple[str, int, str]]:
    """Return (file, line, template) of every message logged in ``sources`` {name: source}."""
    templates = _Templates(*_index(sources))
    found = []
    for name, source in sources.items():
        tree = ast.parse(source)
        scopes = [(tree, {})] + [(f, _locals(f)) for f in ast.walk(tree)
                                 if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))]
        seen = set()
        for scope, local in reversed(scopes):   # innermost function first: its locals apply
            for call in ast.walk(scope):
                if not isinstance(call, ast.Call) or id(call) in seen:
                    continue
                seen.add(id(call))
                for arg in _message_args(call, name.startswith('ros/')):
                    found += [(name, call.lineno, t) for t in templates.read(arg, local)
                              if _own_words(t)]
    return found


def collect_raised(sources: dict) -> list[tuple[str, int, str]]:
    """
    Return (file, line, template) of every exception message raised in ``sources``.

    They are log messages too: a report's detail is often ``str(exc)``, and the entry points
    print ``cannot start: {exc}``.
    """
    templates = _Templates(*_index(sources))
    found = []
    for name, source in sources.items():
        tree = ast.parse(source)
        for function in [tree] + [f for f in ast.walk(tree) if isinstance(f, ast.FunctionDef)]:
            local = _locals(function) if function is not tree else {}
            for node in (function.body if function is tree else ast.walk(function)):
                if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call) \
                        and node.exc.args:
                    found += [(name, node.lineno, t) for t in templates.read(
                        node.exc.args[0], local) if _own_words(t)]
    return list(dict.fromkeys(found))   # a nested function is walked with its outer one


def _own_words(template: str) -> bool:
    """Tell whether ``template`` has text of its own (not a wrapper such as '{}: {}; {}')."""
    return re.search('[A-Za-z]', template.replace(VALUE, '')) is not None


def package_sources() -> dict:
    """Return every module of the package by its path under mmdff_ros/."""
    return {str(p.relative_to(PACKAGE)): p.read_text() for p in sorted(PACKAGE.rglob('*.py'))}


MESSAGES = collect_messages(package_sources())
RAISED = collect_raised(package_sources())


def test_the_rule_catches_a_message_that_stops_half_way():
    assert sentence_problem('vision_msgs is not installed: ~/detections is not published; '
                            '~/bbox and ~/target are') == "it ends with 'are', which needs a " \
        'continuation'
    for cut in ('the input is', 'waiting for', 'frame dropped (see', 'values:', 'a, b,',
                'send one on the', 'stamp {} is after the'):
        assert sentence_problem(cut) is not None, cut
    for whole in ('vision_msgs is not installed, so ~/detections is not published; ~/bbox and '
                  '~/target are published as usual', 'frame dropped', 'TF: {}',
                  'point ({}, {}) applies to the next frame', 'input_qos auto: {}',
                  'no box is pending (see ~/init_roi)'):
        assert sentence_problem(whole) is None, whole


def test_the_scan_reads_loggers_reports_and_prints_with_their_literal_parts():
    source = """
HINT = 'raise the buffer to'
def f(node, report, log, exc):
    node.get_logger().warning(f'{exc} happened and')
    report('topic', 'kind', f'the detail of {exc}', HINT)
    log('a ' + ('b' if exc else 'c,'))
    print(f'tool: cannot start: {exc}')
    node.get_logger().info(_line(exc))
def _line(x):
    return f'started on {x}, with'
"""
    found = {t for _, _, t in collect_messages({'ros/fake.py': source})}
    assert found == {'{} happened and', 'the detail of {}', 'raise the buffer to', 'a b', 'a c,',
                     'tool: cannot start: {}', 'started on {}, with'}
    bad = {t for t in found if sentence_problem(t)}
    assert bad == {'{} happened and', 'raise the buffer to', 'a c,', 'started on {}, with'}
    raised = 'def g(x):\n    if x:\n        raise ValueError(f"x is {x} and")\n'
    assert collect_raised({'fake.py': raised}) == [('fake.py', 3, 'x is {} and')]


def test_the_package_logs_messages_at_all():
    files = {name for name, _, _ in MESSAGES}
    assert len(MESSAGES) > 80 and {'ros/node.py', 'ros/inputs.py', 'controller.py',
                                   'ros/demo.py', 'ros/initial_box.py'} <= files
    assert len(RAISED) > 200


@pytest.mark.parametrize('name, line, message', MESSAGES,
                         ids=[f'{n}:{line}' for n, line, _ in MESSAGES])
def test_every_log_message_is_a_whole_sentence(name, line, message):
    problem = sentence_problem(message)
    assert problem is None, f'{name}:{line}: {message!r}: {problem}'


@pytest.mark.parametrize('name, line, message', RAISED,
                         ids=[f'{n}:{line}' for n, line, _ in RAISED])
def test_every_exception_message_is_a_whole_sentence(name, line, message):
    problem = sentence_problem(message)
    assert problem is None, f'{name}:{line}: {message!r}: {problem}'
