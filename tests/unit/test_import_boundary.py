"""The ROS-free library parts never import rclpy or message packages (docs/architecture.md section 3).

Checked twice: statically (every import statement in every library file, including those
inside functions, plus importlib.import_module / __import__ calls with a literal name),
and dynamically (importing every library module in a fresh interpreter must not load
rclpy or a message package, whatever the transitive imports).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

import helpers
from layers import CORE, LAYERS

# (package folder, import name of the library part) relative to the repository root:
# the core layer of tests/layers.py (a package root there stands for its loose modules
# and is not itself a library part).
LIBRARY_PARTS = [(name.split('.')[0], name) for name, layer in LAYERS.items()
                 if layer == CORE and '.' in name]
# Top-level modules that belong to ROS: the client library, its C layers and interface
# packages (*_msgs, *_srvs, *_interfaces, *_actions, rosidl_*).
FORBIDDEN_EXACT = {'rclpy', 'rpyutils', 'rmw', 'rcl', 'launch', 'launch_ros'}
FORBIDDEN_SUFFIXES = ('_msgs', '_srvs', '_interfaces', '_actions')
FORBIDDEN_PREFIXES = ('rosidl_', 'rcl_', 'rclpy_')


def is_forbidden(module: str) -> bool:
    top = module.split('.')[0]
    return (top in FORBIDDEN_EXACT or top.endswith(FORBIDDEN_SUFFIXES)
            or top.startswith(FORBIDDEN_PREFIXES))


def library_files() -> list[tuple[str, Path]]:
    """(module name, path) of every library module that exists in the tree."""
    found = []
    for folder, dotted in LIBRARY_PARTS:
        base = helpers.REPO_ROOT / folder / Path(*dotted.split('.'))
        if base.with_suffix('.py').is_file():          # a single-module library part
            found.append((dotted, base.with_suffix('.py')))
        if not base.is_dir():
            continue                                   # not written yet: nothing to check
        for path in sorted(base.rglob('*.py')):
            rel = path.relative_to(helpers.REPO_ROOT / folder).with_suffix('')
            parts = list(rel.parts)
            if parts[-1] == '__init__':
                parts.pop()
            found.append(('.'.join(parts), path))
    return found


def imported_names(tree: ast.AST, module: str, is_package: bool) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``tree``, relative ones resolved."""
    names: list[tuple[int, str]] = []
    package_parts = module.split('.') if is_package else module.split('.')[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package_parts[:len(package_parts) - node.level + 1]
                target = '.'.join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ''
            names.append((node.lineno, target))
            # `from pkg import name` may import a submodule pkg.name: check both.
            names += [(node.lineno, f'{target}.{a.name}') for a in node.names if a.name != '*']
        elif isinstance(node, ast.Call):
            func = node.func
            called = func.attr if isinstance(func, ast.Attribute) else getattr(func, 'id', '')
            if (called in ('import_module', '__import__') and node.args
                    and isinstance(node.args[0], ast.Constant)
                    and isinstance(node.args[0].value, str)):
                names.append((node.lineno, node.args[0].value))
    return names


def test_library_parts_found() -> None:
    # Guards the test itself: at least the learning library exists, so a typo in
    # LIBRARY_PARTS cannot make both checks pass vacuously.
    modules = [m for m, _ in library_files()]
    assert any(m.startswith('swarm_pso_node.learning') for m in modules), modules


def test_library_sources_do_not_import_ros() -> None:
    violations = []
    for module, path in library_files():
        try:
            tree = ast.parse(path.read_text(), filename=str(path))
        except SyntaxError as exc:
            violations.append(f'{path}: syntax error: {exc}')
            continue
        for line, name in imported_names(tree, module, path.name == '__init__.py'):
            if is_forbidden(name):
                violations.append(f'{path.relative_to(helpers.REPO_ROOT)}:{line}: '
                                  f'imports {name}')
    assert not violations, 'ROS imports in the ROS-free library:\n' + '\n'.join(violations)


# Run in a fresh interpreter: the test process itself may already have rclpy loaded.
_PROBE = r'''
import importlib, json, sys
def forbidden():
    return sorted(m for m in sys.modules if FORBIDDEN(m))
result = {}
for module in MODULES:
    before = set(forbidden())
    try:
        importlib.import_module(module)
    except Exception as exc:
        result[module] = 'import failed: %s: %s' % (type(exc).__name__, exc)
        continue
    new = sorted(set(forbidden()) - before)
    if new:
        result[module] = 'loaded ' + ', '.join(new)
print(json.dumps(result))
'''


def test_library_modules_do_not_load_ros() -> None:
    modules = [m for m, _ in library_files()]
    predicate = (
        f'lambda m: (m.split(".")[0] in {sorted(FORBIDDEN_EXACT)!r} '
        f'or m.split(".")[0].endswith({FORBIDDEN_SUFFIXES!r}) '
        f'or m.split(".")[0].startswith({FORBIDDEN_PREFIXES!r}))')
    code = f'MODULES = {modules!r}\nFORBIDDEN = {predicate}\n' + _PROBE
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    if proc.returncode != 0:
        pytest.fail(f'import probe crashed:\n{proc.stdout}\n{proc.stderr}')
    problems = json.loads(proc.stdout.strip().splitlines()[-1])
    assert not problems, 'library modules that load ROS or fail to import:\n' + '\n'.join(
        f'{m}: {why}' for m, why in problems.items())


@pytest.mark.parametrize('name, bad', [
    ('rclpy.node', True), ('std_msgs.msg', True), ('swarm_msgs', True), ('std_srvs', True),
    ('rosidl_runtime_py', True), ('numpy', False), ('swarm_pso_node.learning', False),
    ('yaml', False)])
def test_forbidden_rule(name: str, bad: bool) -> None:
    assert is_forbidden(name) is bad


def test_static_check_sees_nested_and_relative_imports() -> None:
    source = ('import numpy\n'
              'def f():\n    import rclpy\n'
              'from . import stats\n'
              'from std_msgs.msg import Header\n'
              'import importlib\nimportlib.import_module("geometry_msgs.msg")\n')
    names = {n for _, n in imported_names(ast.parse(source), 'swarm_pso_node.learning.x',
                                          False)}
    assert {'rclpy', 'swarm_pso_node.learning.stats', 'std_msgs.msg',
            'geometry_msgs.msg'} <= names
