"""
Start the package's executables as processes (as ``ros2 run`` does) and stop them cleanly.

A minimal stand-in for ``ros2 launch`` on machines without the launch package: each process runs
``<prefix>/lib/ppts_teleop/<exe> [args] --ros-args [-r __node:=name] [--params-file f] [-p k:=v]``
in its own session, with its output in a log file; :meth:`Graph.stop` sends SIGINT in reverse start
order and collects the exit statuses.
"""
import ctypes
from dataclasses import dataclass, field
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

PACKAGE = 'ppts_teleop'

__all__ = ['Graph', 'Launched', 'find_prefix', 'strip_ros_args', 'config_file', 'ros_value',
           'cpu_seconds', 'cpu_shares']

_CLK_TCK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid):
    """User + system CPU time (s) used so far by process ``pid`` (``/proc/<pid>/stat``)."""
    with open(f'/proc/{pid}/stat') as handle:
        fields = handle.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / _CLK_TCK      # utime, stime (fields 14, 15)


def cpu_shares(before, after, wall):
    """Cores used per name between two :meth:`Graph.cpu_times` snapshots ``wall`` s apart."""
    return {name: round((after[name] - before[name]) / wall, 3)
            for name in before if name in after and wall > 0.0}


def find_prefix():
    """Return the prefix holding ``lib/ppts_teleop`` (AMENT_PREFIX_PATH or this script's)."""
    for entry in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if entry and (Path(entry) / 'lib' / PACKAGE).is_dir():
            return Path(entry)
    here = Path(sys.argv[0]).resolve().parent
    if here.name == PACKAGE and here.parent.name == 'lib':
        return here.parent.parent
    raise FileNotFoundError(
        f'cannot find lib/{PACKAGE}: source install/setup.bash (AMENT_PREFIX_PATH) first')


def config_file(name, prefix=None):
    """Installed params file ``share/ppts_teleop/config/<name>``."""
    path = (prefix or find_prefix()) / 'share' / PACKAGE / 'config' / name
    if not path.is_file():
        raise FileNotFoundError(f'params file {path} not found')
    return path


def _child_setup(niceness):
    """Return the child's set-up: SIGTERM when the launcher dies (prctl PDEATHSIG), nice level."""
    def setup():
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass
        if niceness:
            os.nice(niceness)
    return setup


def strip_ros_args(argv):
    """Command-line arguments before ``--ros-args`` (tools accept and ignore ROS arguments)."""
    argv = list(argv)
    return argv[:argv.index('--ros-args')] if '--ros-args' in argv else argv


@dataclass
class Launched:
    """One started process and where its output goes."""

    name: str
    cmd: list
    proc: subprocess.Popen
    log_path: Path
    exit_status: object = None
    _log: object = field(default=None, repr=False)

    def alive(self):
        """Tell whether the process still runs."""
        return self.proc.poll() is None

    def wait_logged(self, text, timeout):
        """Wait until the process's log has ``text`` (True), it ends or ``timeout`` s pass."""
        deadline = time.monotonic() + timeout
        while True:
            if text.encode() in self.log_path.read_bytes():
                return True
            if not self.alive() or time.monotonic() >= deadline:
                return False
            time.sleep(0.05)


class Graph:
    """A set of processes started from one prefix, stopped together."""

    def __init__(self, log_dir, prefix=None, env=None, placement=None):
        """``placement(name)`` may return (command prefix, extra environment) per process."""
        self.prefix = Path(prefix) if prefix else find_prefix()
        self.placement = placement
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.env = dict(os.environ if env is None else env)
        self.env['PYTHONUNBUFFERED'] = '1'
        self.processes = []

    def start(self, exe, args=(), name=None, params_files=(), params=None, remaps=(), nice=0):
        """
        Start ``exe`` (``name`` renames its node: ``-r __node:=name``); return a Launched.

        ``nice`` > 0 lowers the process's CPU priority (the control loop keeps the default).
        """
        name = name or exe
        cmd = [str(self.prefix / 'lib' / PACKAGE / exe), *map(str, args), '--ros-args']
        if name != exe:
            cmd += ['-r', f'__node:={name}']
        for remap in remaps:
            cmd += ['-r', remap]
        for path in params_files:
            cmd += ['--params-file', str(path)]
        for key, value in (params or {}).items():
            cmd += ['-p', f'{key}:={ros_value(value)}']
        wrap, extra_env = self.placement(name) if self.placement else ((), {})
        cmd = [*wrap, *cmd]
        log_path = self.log_dir / f'{name}.log'
        log = open(log_path, 'wb')
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, env={**self.env, **extra_env},
                                start_new_session=True,
                                preexec_fn=_child_setup(nice))
        launched = Launched(name, cmd, proc, log_path, _log=log)
        self.processes.append(launched)
        return launched

    def cpu_times(self):
        """Return {name: CPU seconds so far} of the running processes."""
        times = {}
        for launched in self.processes:
            try:
                times[launched.name] = cpu_seconds(launched.proc.pid)
            except (OSError, IndexError, ValueError):
                pass  # ended meanwhile
        return times

    def dead(self):
        """List the processes that ended on their own."""
        return [p for p in self.processes if p.exit_status is None and not p.alive()]

    def stop(self, names=None, timeout=10.0):
        """
        SIGINT the named processes (default: all, newest first); return {name: exit status}.

        A process still running after ``timeout`` is killed and reported with status None.
        """
        chosen = [p for p in reversed(self.processes) if names is None or p.name in names]
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C waits too
        for launched in chosen:
            if launched.alive():
                launched.proc.send_signal(signal.SIGINT)
        deadline = time.monotonic() + timeout
        for launched in chosen:
            try:
                launched.exit_status = launched.proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                launched.proc.kill()
                launched.proc.wait(5)
                launched.exit_status = None
            if launched._log:
                launched._log.close()
                launched._log = None
        signal.signal(signal.SIGINT, previous)
        return {p.name: p.exit_status for p in chosen}


def ros_value(value):
    """Render ``value`` as a ``-p name:=value`` command-line value."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(ros_value(v) for v in value) + ']'
    return str(value)
