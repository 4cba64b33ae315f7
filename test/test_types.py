"""Types of the pure core: every public function annotated, and mypy (config in mypy.ini) clean."""
import ast
from pathlib import Path
import subprocess
import sys

import pytest

REPO = Path(__file__).resolve().parents[1]
CORE = REPO / 'ppts_teleop' / 'core'

pytestmark = pytest.mark.linter


def _public_functions(tree):
    """Yield (qualified name, node) of the public functions and methods of a module."""
    def walk(body, prefix):
        for node in body:
            if isinstance(node, ast.ClassDef) and not node.name.startswith('_'):
                yield from walk(node.body, prefix + node.name + '.')
            elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if not node.name.startswith('_') or node.name == '__init__':
                    yield prefix + node.name, node
    yield from walk(tree.body, '')


def _unannotated(node):
    """Return the names of the parameters (and 'return') of ``node`` that lack a hint."""
    args = node.args
    params = args.posonlyargs + args.args + args.kwonlyargs
    params += [a for a in (args.vararg, args.kwarg) if a is not None]
    missing = [p.arg for i, p in enumerate(params)
               if p.annotation is None and not (i == 0 and p.arg in ('self', 'cls'))]
    if node.returns is None and node.name != '__init__':
        missing.append('return')
    return missing


def test_public_functions_of_core_have_type_hints():
    """Each public function and method of ppts_teleop/core has hints on arguments and return."""
    findings = []
    for path in sorted(CORE.glob('*.py')):
        tree = ast.parse(path.read_text(), filename=str(path))
        for name, node in _public_functions(tree):
            missing = _unannotated(node)
            if missing:
                findings.append(f'{path.relative_to(REPO)}:{node.lineno} {name}: '
                                f'{", ".join(missing)}')
    assert not findings, f'{len(findings)} public functions without type hints:\n' + \
        '\n'.join(findings)


def test_mypy_passes_on_core():
    """Mypy, the pinned checker, finds no type error in ppts_teleop/core."""
    result = subprocess.run([sys.executable, '-m', 'mypy', '--config-file', 'mypy.ini'],
                            cwd=REPO, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
