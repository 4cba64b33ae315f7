"""Each imported distribution is pinned (requirements.txt) and declared (package.xml)."""
import ast
import functools
from importlib import metadata
from pathlib import Path
import re
import sys
import xml.etree.ElementTree as ET

import pytest

REPO = Path(__file__).resolve().parents[1]
SOURCES = ['ppts_teleop', 'launch', 'test', 'setup.py']

pytestmark = pytest.mark.linter

# Modules whose distribution importlib.metadata cannot see (pin ships pinocchio in a cmeel prefix).
DISTRIBUTION_OF = {'pinocchio': 'pin'}

# rosdep keys of the Python libraries the package imports; ROS packages are their own key.
# '-pip' keys name packages that rosdep installs with pip (no Debian package).
ROSDEP_KEY = {
    'cryptography': 'python3-cryptography',
    'filterpy': 'python3-filterpy-pip',
    'lz4': 'python3-lz4',
    'matplotlib': 'python3-matplotlib',
    'numba': 'python3-numba-pip',
    'numpy': 'python3-numpy',
    'pinocchio': 'pinocchio',
    'pytest': 'python3-pytest',
    'rosbags': 'python3-rosbags-pip',
    'ruamel': 'python3-ruamel.yaml',
    'scipy': 'python3-scipy',
    'yaml': 'python3-yaml',
}
RUN_TAGS = ('depend', 'exec_depend')
TEST_TAGS = RUN_TAGS + ('test_depend',)


def _normalize(name):
    return re.sub(r'[-_.]+', '-', name).lower()


def _local_modules():
    """Names importable from the source tree itself: the package and the test helpers."""
    names = {'ppts_teleop'}
    for top in SOURCES:
        root = REPO / top
        files = [root] if root.is_file() else root.rglob('*.py')
        names.update(path.stem for path in files)
    return names


def _imports(top):
    """Map each top-level module imported under ``top`` to the files that import it."""
    root = REPO / top
    found = {}
    for path in ([root] if root.is_file() else sorted(root.rglob('*.py'))):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                modules = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                modules = [node.module]
            else:
                continue
            for module in modules:
                found.setdefault(module.split('.')[0], set()).add(str(path.relative_to(REPO)))
    return found


def _external(tops):
    """Map the imported modules of ``tops`` that are neither standard nor local to their files."""
    local = _local_modules()
    found = {}
    for top in tops:
        for module, files in _imports(top).items():
            if module not in sys.stdlib_module_names and module not in local:
                found.setdefault(module, set()).update(files)
    return found


@functools.lru_cache(maxsize=None)
def _installed():
    return metadata.packages_distributions()


def _distributions(module):
    if module in DISTRIBUTION_OF:
        return [DISTRIBUTION_OF[module]]
    return _installed().get(module, [])


def _pins():
    pins = {}
    for line in (REPO / 'requirements.txt').read_text().splitlines():
        line = line.split('#', 1)[0].strip()
        if line:
            name, sep, version = line.partition('==')
            assert sep and version, f'requirements.txt: {line!r} is not name==version'
            pins[_normalize(name)] = version
    return pins


def _is_pinned(distribution, pins):
    name = _normalize(distribution)
    # ros-<pkg> comes from the ros-jazzy-<pkg> wheel, which is what requirements.txt pins
    return name in pins or (name.startswith('ros-') and 'ros-jazzy-' + name[4:] in pins)


def _declared(tags):
    root = ET.parse(REPO / 'package.xml').getroot()
    return {element.text.strip() for tag in tags for element in root.iter(tag)}


def _rosdep_key(module):
    """Return the rosdep key of an imported module (None when unknown to this test)."""
    if module in ROSDEP_KEY:
        return ROSDEP_KEY[module]
    distributions = _distributions(module)
    if not distributions or any(d.startswith('ros-') for d in distributions):
        # a ROS package (installed from a ros-jazzy wheel, or only under ROS like launch_ros)
        return module
    return None


def test_requirements_are_exact_pins():
    """Each line of requirements.txt is name==version, and no distribution is pinned twice."""
    lines = [line.split('#', 1)[0].strip()
             for line in (REPO / 'requirements.txt').read_text().splitlines()]
    names = [_normalize(line.partition('==')[0]) for line in lines if line]
    assert len(_pins()) == len(names), 'a distribution is pinned twice'


def test_every_imported_distribution_is_pinned():
    """The distributions of all third-party imports of the package and its tests are pinned."""
    pins = _pins()
    problems = []
    for module, files in sorted(_external(['ppts_teleop', 'test']).items()):
        distributions = _distributions(module)
        if not distributions:
            problems.append(f'{module} (imported by {", ".join(sorted(files))}) is not installed')
        elif not any(_is_pinned(d, pins) for d in distributions):
            problems.append(f'{module} (imported by {", ".join(sorted(files))}) comes from '
                            f'{" or ".join(distributions)}, not pinned in requirements.txt')
    assert not problems, '\n'.join(problems)


@pytest.mark.parametrize('tops, tags', [(['ppts_teleop', 'launch'], RUN_TAGS),
                                        (['test'], TEST_TAGS)],
                         ids=['exec_depend', 'test_depend'])
def test_every_import_is_declared_in_package_xml(tops, tags):
    """Each imported ROS package or library has its rosdep key in package.xml."""
    declared = _declared(tags)
    problems = []
    for module, files in sorted(_external(tops).items()):
        key = _rosdep_key(module)
        if key is None:
            problems.append(f'{module} (imported by {", ".join(sorted(files))}): no rosdep key '
                            'known, add it to ROSDEP_KEY here and to package.xml')
        elif key not in declared:
            problems.append(f'{module} (imported by {", ".join(sorted(files))}): package.xml '
                            f'lacks <{tags[-1]}>{key}</{tags[-1]}>')
    assert not problems, '\n'.join(problems)
