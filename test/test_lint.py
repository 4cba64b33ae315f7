"""Style checks over the package, run as a ROS package's test_flake8.py and test_pep257.py do."""
from pathlib import Path

from ament_flake8.main import main_with_errors
from ament_pep257.main import main
import pytest

REPO = Path(__file__).resolve().parents[1]
# The whole source tree ('.'), as ament's defaults check it, less colcon's output folders.
ARGV = ['.', '--exclude', 'build', 'install', 'log']


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    """Report no finding of ament_flake8 with its ROS default configuration."""
    monkeypatch.chdir(REPO)
    rc, errors = main_with_errors(argv=ARGV)
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + '\n'.join(errors)


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch):
    """Report no finding of ament_pep257 with its ROS default ('ament') convention."""
    monkeypatch.chdir(REPO)
    rc = main(argv=ARGV)
    assert rc == 0, 'Found code style errors / warnings'
