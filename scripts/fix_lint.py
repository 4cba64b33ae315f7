#!/usr/bin/env python3
"""
Fix the mechanical findings of ament_flake8 and ament_pep257 in place.

Two kinds are rewritten, both without changing what the code does:
- D213 (ament_pep257): a multi-line docstring's summary moves to the line after the quotes.
- I100/I101 (flake8-import-order, google style as ament_flake8 configures it): each run of
  module-level imports is sorted by the checker's own key, its groups (standard library,
  third party, ...) separated by one blank line, and the names of a 'from' import sorted.
  Comment lines directly above an import move with it.

Usage: python scripts/fix_lint.py FILE.py ... ; then run ament_flake8 and ament_pep257 again:
the remaining findings need a person (wording of a docstring, a literal for dict(), quotes).
"""
import ast
import os
import sys

from flake8_import_order import ImportVisitor
from flake8_import_order.styles import Google

MAX_LINE = 99


def _docstring_nodes(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                yield body[0].value


def fix_d213(lines):
    """Move the summary of each multi-line docstring to its second line; return the count."""
    tree = ast.parse(''.join(lines))
    count = 0
    for node in sorted(_docstring_nodes(tree), key=lambda n: -n.lineno):
        if node.end_lineno == node.lineno:
            continue
        line = lines[node.lineno - 1]
        start = node.col_offset
        head = line[start:]
        prefix_len = len(head) - len(head.lstrip('rRuUbB'))
        quotes = head[prefix_len:prefix_len + 3]
        if quotes not in ('"""', "'''"):
            continue
        cut = start + prefix_len + 3
        if line[cut:].strip() == '':
            continue
        lines[node.lineno - 1] = line[:cut] + '\n' + ' ' * start + line[cut:]
        count += 1
    return count


def _classify(tree):
    visitor = ImportVisitor([], [])
    visitor.visit(tree)
    return {imp.lineno: imp for imp in visitor.imports}


def _from_text(node, names):
    module = '.' * node.level + (node.module or '')
    one_line = 'from %s import %s' % (module, ', '.join(names))
    if len(one_line) <= MAX_LINE:
        return [one_line + '\n']
    out, current = [], 'from %s import (' % module
    indent = ' ' * len(current)
    for i, name in enumerate(names):
        piece = name + (', ' if i < len(names) - 1 else ')')
        if len(current) + len(piece.rstrip()) > MAX_LINE:
            out.append(current.rstrip() + '\n')
            current = indent
        current += piece
    out.append(current + '\n')
    return out


def _alias(alias):
    return alias.name + (' as ' + alias.asname if alias.asname else '')


def _is_local(root, here):
    """Tell whether ``root`` is this project's own package or a module beside the file."""
    return os.path.isfile(os.path.join(os.getcwd(), root, '__init__.py')) \
        or os.path.isfile(os.path.join(here, root + '.py'))


def fix_imports(lines, here='.'):
    """
    Sort each run of module-level imports as the google style wants; return True if changed.

    A blank line separates the groups, and the project's own modules from the others.
    """
    tree = ast.parse(''.join(lines))
    classified = _classify(tree)
    body = tree.body
    runs, run = [], []
    for stmt in body:
        if isinstance(stmt, (ast.Import, ast.ImportFrom)) and stmt.lineno in classified:
            run.append(stmt)
        else:
            if run:
                runs.append(run)
            run = []
    if run:
        runs.append(run)
    changed = False
    for run in reversed(runs):
        first = run[0].lineno - 1
        while first > 0 and lines[first - 1].lstrip().startswith('#') \
                and not lines[first - 1].startswith('#!'):
            first -= 1
        last = run[-1].end_lineno
        blocks = []
        for i, stmt in enumerate(run):
            top = stmt.lineno - 1
            while top > first and lines[top - 1].lstrip().startswith('#'):
                top -= 1
            if i == 0:
                top = first
            comments = [c for c in lines[top:stmt.lineno - 1] if c.strip()]
            text = lines[stmt.lineno - 1:stmt.end_lineno]
            imp = classified[stmt.lineno]
            if isinstance(stmt, ast.ImportFrom):
                names = sorted(stmt.names, key=lambda a: Google.name_key(a.name))
                if [a.name for a in names] != [a.name for a in stmt.names]:
                    tail = text[-1].rstrip('\n')
                    comment = tail[tail.index('#'):] if '#' in tail else ''
                    text = _from_text(stmt, [_alias(a) for a in names])
                    if comment:
                        text[-1] = text[-1].rstrip('\n') + '  ' + comment + '\n'
            key = Google.import_key(imp._replace(names=sorted(imp.names, key=Google.name_key)))
            local = _is_local(imp.package or '', here)
            blocks.append((key, (imp.type, local), comments + text))
        ordered = sorted(blocks, key=lambda b: b[0])
        out, previous = [], None
        for _, kind, text in ordered:
            if previous is not None and (previous[1] != kind[1] or not Google.same_section(
                    _Typed(previous[0]), _Typed(kind[0]))):
                out.append('\n')
            out.extend(text)
            previous = kind
        if out != lines[first:last]:
            lines[first:last] = out
            changed = True
    return changed


class _Typed:
    def __init__(self, type_):
        self.type = type_


def main(paths):
    """Fix each file in place and print what changed."""
    for path in paths:
        with open(path) as f:
            lines = f.readlines()
        before = list(lines)
        sorted_ = fix_imports(lines, os.path.dirname(os.path.abspath(path)))
        lines = ''.join(lines).splitlines(keepends=True)
        moved = fix_d213(lines)
        lines = ''.join(lines).splitlines(keepends=True)
        if lines != before:
            with open(path, 'w') as f:
                f.writelines(lines)
            print('%s: %d docstring(s), imports %s' % (
                path, moved, 'sorted' if sorted_ else 'unchanged'))


if __name__ == '__main__':
    main(sys.argv[1:])
