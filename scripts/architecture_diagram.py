"""
Draw docs/architecture.png: the layers of ppts_teleop, measured from the code's own imports.

Each box is one concept group of files (GROUPS below, top floor first); its width is its lines
of code. An arrow A -> B says files of A import files of B (the number: file pairs). Every
arrow should point down: an arrow that points up or sideways is drawn red and printed, and the
script exits 1 if one of them is a module-level import. Imports inside a function (lazy) are
dashed; ``if TYPE_CHECKING`` imports
are not imports at run time and are left out. Usage: ``python scripts/architecture_diagram.py``.
"""
import ast
from collections import Counter
from pathlib import Path
import sys

REPO = Path(__file__).resolve().parents[1]
PKG = REPO / 'ppts_teleop'

# (floor, group, description, files relative to ppts_teleop/, by prefix or exact name)
GROUPS = [
    (0, 'bench', 'benchmarks (make bench)', ['bench']),
    (1, 'tools', 'command-line tools: paper_results, demo, report, replay, bags, two-host',
     ['tools/']),
    (2, 'nodes', 'rclpy nodes: ROS wiring only; parameters, runtime, background listener',
     ['nodes/']),
    (3, 'teleop loops', 'what a node and the replay both run',
     ['core/master_loop.py', 'core/relay_loop.py', 'core/remote_loop.py', 'core/run_stats.py',
      'core/teleop_pipeline.py']),
    (4, 'parameters', 'one schema per node: declarations, params files, typed configs',
     ['core/params/']),
    (5, 'operator & link', 'hands, fusion, clutch, delay, reference, watchdog, safety',
     ['core/operator.py', 'core/kalman_fusion.py', 'core/clutch.py', 'core/delay_line.py',
      'core/reference_generator.py', 'core/watchdog.py', 'core/keepalive.py',
      'core/deadline.py', 'core/safety.py']),
    (5, 'simulation', 'hardware + the one loop',
     ['core/sim_hardware.py', 'core/command_watchdog.py', 'core/closed_loop.py',
      'core/simulator.py']),
    (5, 'paper', 'printed law, comparison, IV.A',
     ['core/controller_paper.py', 'core/comparison.py', 'core/planar_robot.py']),
    (6, 'control', 'ControlStep + Controller, the practical law, its config and admissible T, '
     'sigma, EBLF, constraints, triggers',
     ['core/controller.py', 'core/controller_practical.py', 'core/practical_config.py',
      'core/settling_time.py', 'core/controller_kernel.py', 'core/sigma.py', 'core/eblf.py',
      'core/constraints.py', 'core/trigger', 'core/reference.py']),
    (7, 'robot', 'model, kinematics, plant, predictor',
     ['core/robot_model.py', 'core/scara.py', 'core/plant.py', 'core/dynamics2.py',
      'core/feedback_predictor.py']),
    (7, 'bags & wire', 'rosbag2 read/write, CDR images',
     ['core/bags/', 'core/bag_io.py', 'core/cdr.py', 'core/cdr_fields.py']),
    (8, 'base', 'errors, numerics switch, clock jumps',
     ['core/errors.py', 'core/numerics.py', 'core/clock_jump.py', 'core/__init__.py',
      '__init__.py']),
]


def group_of(rel):
    """Return the index in GROUPS of the file ``rel`` (first matching prefix wins)."""
    for i, (_, _, _, prefixes) in enumerate(GROUPS):
        for prefix in prefixes:
            if rel == prefix or (prefix.endswith('/') and rel.startswith(prefix)) or (
                    not prefix.endswith('.py') and rel.startswith(prefix)):
                return i
    raise SystemExit(f'{rel}: in no group of scripts/architecture_diagram.py')


def _type_checking_nodes(tree):
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and 'TYPE_CHECKING' in ast.unparse(node.test):
            skip.update(id(n) for n in ast.walk(node))
    return skip


def imports(path):
    """Yield (module, lazy) for each ppts_teleop import of ``path``."""
    tree = ast.parse(path.read_text())
    skip = _type_checking_nodes(tree)
    top = {id(n) for n in tree.body}
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        names = []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module] + [f'{node.module}.{a.name}' for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            if name.startswith('ppts_teleop.'):
                yield name, id(node) not in top


def module_file(module):
    """Return the file of ``module`` relative to ppts_teleop/, or None."""
    parts = module.split('.')[1:]
    for candidate in (Path(*parts).with_suffix('.py'), Path(*parts) / '__init__.py'):
        if (PKG / candidate).is_file():
            return candidate.as_posix()
    return None


def measure():
    """Return (lines per group, files per group, Counter of (a, b, lazy) file pairs)."""
    lines, files, edges = Counter(), {}, Counter()
    for path in sorted(PKG.rglob('*.py')):
        rel = path.relative_to(PKG).as_posix()
        a = group_of(rel)
        lines[a] += len(path.read_text().splitlines())
        files.setdefault(a, []).append(path.name)
        seen = set()
        for module, lazy in imports(path):
            target = module_file(module)
            if target is None or target == rel or (target, lazy) in seen:
                continue
            seen.add((target, lazy))
            b = group_of(target)
            if a != b:
                edges[(a, b, lazy)] += 1
    return lines, files, edges


def draw(lines, files, edges, out):
    """Draw the floors, boxes and arrows into ``out`` (PNG); return the upward arrows."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    floors = sorted({f for f, *_ in GROUPS})
    width, gap, height = 16.0, 0.35, 1.35
    fig, ax = plt.subplots(figsize=(16, 1.6 * len(floors) + 1.2))
    boxes = {}
    per_floor_lines = Counter()
    for i, (floor, *_rest) in enumerate(GROUPS):
        per_floor_lines[floor] += lines[i]
    biggest = max(per_floor_lines.values())
    for floor in floors:
        members = [i for i, g in enumerate(GROUPS) if g[0] == floor]
        span = max(width * per_floor_lines[floor] / biggest, 5.2 * len(members))
        widths = [max(span * lines[i] / per_floor_lines[floor], 4.8) for i in members]
        fit = min(1.0, (width - gap * (len(members) - 1)) / sum(widths))
        widths = [w * fit for w in widths]
        x = (width - sum(widths) - gap * (len(members) - 1)) / 2.0
        y = -floor * (height + 0.55)
        for i, w in zip(members, widths):
            boxes[i] = (x, y, w, height)
            _, name, text, _ = GROUPS[i]
            ax.add_patch(FancyBboxPatch((x, y), w, height, boxstyle='round,pad=0.02',
                                        fc='#dbe7f3', ec='#2c5d8f', lw=1.4))
            ax.text(x + 0.12, y + height - 0.22, f'{name}  ({lines[i]} lines)',
                    fontsize=10, weight='bold', va='top')
            ax.text(x + 0.12, y + height - 0.55, _wrap(text, int(w * 13)), fontsize=7,
                    va='top')
            names = ', '.join(n[:-3] for n in files[i] if n != '__init__.py')
            ax.text(x + 0.12, y + 0.1, _wrap(names, int(w * 14)), fontsize=6, va='bottom',
                    color='#333333')
            x += w + gap
    upward = []
    ground = len(GROUPS) - 1                      # base: used by most groups, not drawn
    for (a, b, lazy), count in sorted(edges.items()):
        ax_, ay, aw, ah = boxes[a]
        bx, by, bw, bh = boxes[b]
        down = GROUPS[a][0] < GROUPS[b][0]
        if not down:
            upward.append((GROUPS[a][1], GROUPS[b][1], count, lazy))
        if b == ground:
            continue
        # leave from the side of A that faces B and arrive on the side of B that faces A
        start = (ax_ + aw * (0.25 + 0.5 * (bx + bw / 2.0) / width), ay)
        end = (bx + bw * (0.25 + 0.5 * (ax_ + aw / 2.0) / width), by + bh)
        if not down:
            start, end = (ax_ + aw * 0.5, ay + ah), (bx + bw * 0.9, by)
        color = '#5a6b7d' if down else '#c0392b'
        ax.add_patch(FancyArrowPatch(start, end, arrowstyle='-|>', mutation_scale=10,
                                     color=color, lw=0.5 + 0.12 * min(count, 12),
                                     ls='--' if lazy else '-', alpha=0.75,
                                     connectionstyle='arc3,rad=0.08'))
        mid = ((start[0] + end[0]) / 2.0, (start[1] + end[1]) / 2.0)
        ax.text(*mid, str(count), fontsize=6, color=color, ha='center')
    ax.set_xlim(-0.3, width + 0.3)
    ax.set_ylim(-floors[-1] * (height + 0.55) - 0.3, height + 0.9)
    ax.axis('off')
    users = sum(1 for (a, b, _), _n in edges.items() if b == ground)
    ax.set_title('ppts_teleop: layers measured from the imports (arrow: imports, number: file '
                 'pairs; dashed: inside a function; red: not downward)\n'
                 f'base (errors, numerics) is imported by {users} group pairs: those arrows '
                 'are not drawn', fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return upward


def _wrap(text, width):
    words, lines, line = text.split(' '), [], ''
    for word in words:
        if len(line) + len(word) + 1 > width and line:
            lines.append(line)
            line = word
        else:
            line = f'{line} {word}'.strip()
    return '\n'.join(lines + [line])


def main():
    """Measure, draw docs/architecture.png, print the arrows that do not point down."""
    lines, files, edges = measure()
    upward = draw(lines, files, edges, REPO / 'docs' / 'architecture.png')
    for a, b, count, lazy in upward:
        print(f'not downward: {a} -> {b} ({count} file pairs{", lazy" if lazy else ""})')
    print(f'{sum(lines.values())} lines in {len(GROUPS)} groups, {len(edges)} arrows, '
          f'{len(upward)} not downward; wrote docs/architecture.png')
    return 1 if any(not lazy for *_, lazy in upward) else 0


if __name__ == '__main__':
    sys.exit(main())
