#!/usr/bin/env python3
"""
Fix the mechanical findings of ament_flake8 and ament_pep257 in place.

These kinds are rewritten, none changing what the code does:
- D213 (ament_pep257): a multi-line docstring's summary moves to the line after the quotes.
- I100/I101 (flake8-import-order, google style as ament_flake8 configures it): each run of
  module-level imports is sorted by the checker's own key, its groups (standard library,
  third party, ...) separated by one blank line, and the names of a 'from' import sorted.
  Comment lines directly above an import move with it.
- Q000/Q003 (flake8-quotes): a one-line string in double quotes without a single quote in it
  gets single quotes; one whose escaped single quotes could go gets double quotes.
- C408 (flake8-comprehensions): dict(a=1, b=x) with keyword arguments only becomes
  {'a': 1, 'b': x}; continuation lines aligned on the parenthesis move with it.
- C420: {k: CONSTANT for k in xs} becomes dict.fromkeys(xs, CONSTANT) (an immutable constant).
- C416: [x for x in xs] becomes list(xs), {x for x in xs} set(xs).
A rewrite that would make a line longer than 99 characters is left alone.

Usage: python scripts/fix_lint.py FILE.py ... ; then run ament_flake8 and ament_pep257 again:
what remains needs a person (wording of a docstring, a shadowed builtin, imports after code).
"""
import ast
import io
import os
import sys
import tokenize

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


def _char_col(line, byte_col):
    return len(line.encode('utf-8')[:byte_col].decode('utf-8'))


def _segment(lines, node):
    """Return the source text of a node that spans one line."""
    line = lines[node.lineno - 1]
    return line[_char_col(line, node.col_offset):_char_col(line, node.end_col_offset)]


def _c408(node, lines):
    """Edits turning dict(k=v, ...) into {'k': v, ...}, or None when not applicable."""
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            and node.func.id == 'dict' and not node.args
            and all(k.arg is not None for k in node.keywords)):
        return None
    edits = []
    for kw in node.keywords:
        line = lines[kw.lineno - 1]
        start = _char_col(line, kw.col_offset)
        value_start = _char_col(lines[kw.value.lineno - 1], kw.value.col_offset)
        if kw.value.lineno != kw.lineno:
            return None
        edits.append((kw.lineno, start, value_start, "'%s': " % kw.arg))
    first = lines[node.lineno - 1]
    open_col = _char_col(first, node.col_offset)
    edits.append((node.lineno, open_col, open_col + len('dict('), '{'))
    last = lines[node.end_lineno - 1]
    close_col = _char_col(last, node.end_col_offset)
    edits.append((node.end_lineno, close_col - 1, close_col, '}'))
    return edits


def _comprehension_edit(node, lines):
    """Edit for C420 and C416 on a one-line comprehension, or None."""
    if node.lineno != node.end_lineno or not isinstance(
            node, (ast.DictComp, ast.ListComp, ast.SetComp)):
        return None
    if len(node.generators) != 1:
        return None
    gen = node.generators[0]
    if gen.ifs or gen.is_async or not isinstance(gen.target, ast.Name):
        return None
    iterable = _segment(lines, gen.iter)
    if isinstance(node, ast.DictComp):
        immutable = (int, float, complex, str, bytes, bool, type(None))
        if not (isinstance(node.key, ast.Name) and node.key.id == gen.target.id
                and isinstance(node.value, ast.Constant)
                and isinstance(node.value.value, immutable)):
            return None
        text = 'dict.fromkeys(%s, %s)' % (iterable, _segment(lines, node.value))
    else:
        if not (isinstance(node.elt, ast.Name) and node.elt.id == gen.target.id):
            return None
        text = '%s(%s)' % ('list' if isinstance(node, ast.ListComp) else 'set', iterable)
    line = lines[node.lineno - 1]
    return [(node.lineno, _char_col(line, node.col_offset),
             _char_col(line, node.end_col_offset), text)]


def _apply(lines, edits):
    for lineno, start, end, text in sorted(edits, reverse=True):
        line = lines[lineno - 1]
        lines[lineno - 1] = line[:start] + text + line[end:]


def _try_literal(node, lines):
    """Return the lines with ``node`` rewritten, or None when it is not a finding to fix."""
    edits = _c408(node, lines) or _comprehension_edit(node, lines)
    if not edits:
        return None
    trial = list(lines)
    _apply(trial, edits)
    if isinstance(node, ast.Call) and node.end_lineno > node.lineno:
        # continuation lines aligned just inside 'dict(' move to just inside '{'
        inside = _char_col(lines[node.lineno - 1], node.col_offset) + len('dict(')
        for k in range(node.lineno, node.end_lineno):
            row = trial[k]
            if len(row) - len(row.lstrip(' ')) == inside:
                trial[k] = row[len('dict(') - 1:]
    if any(len(trial[k].rstrip('\n')) > MAX_LINE for k in range(node.lineno - 1, node.end_lineno)):
        return None
    try:
        ast.parse(''.join(trial))
    except SyntaxError:
        return None
    return trial


def fix_literals(lines):
    """Rewrite C408, C420 and C416 findings one at a time (innermost last); return the count."""
    count, rejected = 0, set()
    while True:
        tree = ast.parse(''.join(lines))
        kinds = (ast.Call, ast.DictComp, ast.ListComp, ast.SetComp)
        nodes = sorted((n for n in ast.walk(tree) if isinstance(n, kinds)),
                       key=lambda n: (-n.lineno, -n.col_offset))
        for node in nodes:
            key = ast.dump(node)
            if key in rejected:
                continue
            trial = _try_literal(node, lines)
            if trial is None:
                rejected.add(key)
                continue
            lines[:] = trial
            count += 1
            break
        else:
            return count


def fix_quotes(lines):
    """Rewrite Q000 and Q003 findings on one-line strings; return the count."""
    source = ''.join(lines)
    edits = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type != tokenize.STRING or tok.start[0] != tok.end[0]:
            continue
        text = tok.string
        prefix = text[:len(text) - len(text.lstrip('rRbBuUfF'))]
        body = text[len(prefix):]
        if body[:3] in ('"""', "'''") or len(body) < 2:
            continue
        inner = body[1:-1]
        if body[0] == '"' and "'" not in inner and '\\"' not in inner:
            new = prefix + "'" + inner + "'"                            # Q000
        elif (body[0] == "'" and "\\'" in inner and '"' not in inner
              and 'r' not in prefix.lower()):
            new = prefix + '"' + inner.replace("\\'", "'") + '"'      # Q003
        else:
            continue
        line = tok.start[0]
        edits.append((line, tok.start[1], tok.end[1], new))
    _apply(lines, edits)
    return len(edits)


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
        literals = fix_literals(lines)
        quotes = fix_quotes(lines)
        if lines != before:
            with open(path, 'w') as f:
                f.writelines(lines)
            print('%s: imports %s, %d docstring(s), %d literal(s), %d string(s)' % (
                path, 'sorted' if sorted_ else 'unchanged', moved, literals, quotes))


if __name__ == '__main__':
    main(sys.argv[1:])
