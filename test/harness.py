"""Start the installed executables as ``ros2 run`` does, and wait on them with deadlines."""
import atexit
import fcntl
import os
from pathlib import Path
import shutil
import signal
import subprocess
import tempfile
import time

from ppts_teleop.tools.launcher import ros_value

REPO = Path(__file__).resolve().parents[1]
PACKAGE = 'ppts_teleop'
_LOG_ROOT = []   # this test session's folder of process logs, removed when it ends


def _log_root():
    if not _LOG_ROOT:
        _LOG_ROOT.append(tempfile.mkdtemp(prefix='ppts_test_logs_'))
        atexit.register(shutil.rmtree, _LOG_ROOT[0], ignore_errors=True)
    return _LOG_ROOT[0]


class DomainClaim:
    """A ROS_DOMAIN_ID held with a lock file, so that concurrent test runs never share one."""

    def __init__(self, domain_id, handle):
        self.domain_id = domain_id
        self._handle = handle


def claim_domain(first=101, last=200):
    """Lock and return a free domain id in [first, last] for this process's lifetime."""
    folder = Path(tempfile.gettempdir()) / 'ppts_teleop_domains'
    folder.mkdir(exist_ok=True)
    start = first + os.getpid() % (last - first + 1)
    for k in range(last - first + 1):
        domain = first + (start - first + k) % (last - first + 1)
        handle = open(folder / f'{domain}.lock', 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        return DomainClaim(domain, handle)
    raise RuntimeError('no free ROS domain id for tests')


def prefix():
    """Install prefix of the package (what AMENT_PREFIX_PATH names)."""
    for entry in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if entry and (Path(entry) / 'lib' / PACKAGE).is_dir():
            return Path(entry)
    return REPO / 'install' / PACKAGE


def lib_dir():
    """``<prefix>/lib/ppts_teleop``: where ``ros2 run`` finds the executables."""
    return prefix() / 'lib' / PACKAGE


def share_dir():
    """``<prefix>/share/ppts_teleop``: installed config and models."""
    return prefix() / 'share' / PACKAGE


def config(name):
    """Return the path of the installed params file ``name`` (e.g. 'remote.yaml')."""
    return share_dir() / 'config' / name


class NodeProcess:
    """
    One executable started as ``ros2 run ppts_teleop <exe> [args] --ros-args ...``.

    ``nice`` > 0 lowers its CPU priority (background processes yield to a control loop).

    stdout and stderr go to a log file (read with :meth:`output`), never to a pipe that could fill;
    without ``log_dir`` it is in a folder of the test session, removed when the session ends.
    """

    def __init__(self, exe, args=(), ros_args=(), params_file=None, params=None, env=None,
                 log_dir=None, nice=0):
        self.exe = exe
        cmd = [str(lib_dir() / exe), *map(str, args)]
        extra = list(map(str, ros_args))
        if params_file is not None:
            extra += ['--params-file', str(params_file)]
        for key, value in (params or {}).items():
            extra += ['-p', f'{key}:={ros_value(value)}']
        if extra:
            cmd += ['--ros-args', *extra]
        self.cmd = cmd
        log_dir = Path(log_dir or tempfile.mkdtemp(prefix=f'{exe}_', dir=_log_root()))
        log_dir.mkdir(parents=True, exist_ok=True)
        self.log_path = log_dir / f'{exe}_{os.getpid()}_{int(time.time() * 1e6)}.log'
        self._log = open(self.log_path, 'wb')
        full_env = dict(os.environ)
        full_env['PYTHONUNBUFFERED'] = '1'
        full_env.update(env or {})
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=full_env,
                                     preexec_fn=(lambda: os.nice(nice)) if nice else None)

    def output(self):
        """Return everything the process printed so far (also after it ended)."""
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors='replace')

    def alive(self):
        """Tell whether the process still runs."""
        return self.proc.poll() is None

    def wait_output(self, text, timeout=20.0):
        """Wait until ``text`` appears in the output; return True if it did before ``timeout``."""
        return wait_for(lambda: text in self.output() or not self.alive(), timeout) and \
            text in self.output()

    def interrupt(self, timeout=10.0):
        """Send SIGINT (Ctrl-C); return the exit status (None if killed after ``timeout``)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(5)
            return None
        finally:
            self._log.close()

    def wait(self, timeout):
        """Wait for a process that ends by itself; return its exit status (None on time-out)."""
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.proc.poll() is None:
            self.interrupt()


def wait_for(predicate, timeout, interval=0.05):
    """Poll ``predicate`` until it is true or ``timeout`` seconds pass; return its last value."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() >= deadline:
            return value
        time.sleep(interval)


def make_test_bag(folder, seconds=5.0, rate=10.0, storage='mcap'):
    """
    Write a small rosbag2 bag of std_msgs/String on ``/chatter`` (for tests that need any bag).

    Returns the bag folder. Timestamps start at 1e9 ns and are ``1/rate`` apart.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores

    store = get_typestore(Stores.ROS2_JAZZY)
    string_type = store.types['std_msgs/msg/String']
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    folder = Path(folder)
    with Writer(folder, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection('/chatter', 'std_msgs/msg/String', typestore=store)
        for k in range(int(seconds * rate)):
            data = store.serialize_cdr(string_type(data=f'msg {k}'), 'std_msgs/msg/String')
            writer.write(conn, int(1e9 + k * 1e9 / rate), data)
    return folder


def on_disk(bag, topic):
    """
    Count the messages of ``topic`` a recording (maybe still running) has put on disk so far.

    A copy of the bag folder is indexed as ``bag_reindex`` does after a SIGKILL; 0 while the
    storage files are not yet readable.
    """
    import shutil

    from ppts_teleop.core.bags import BagError
    from ppts_teleop.core.bags.reindex import reindex

    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / 'bag'
        try:
            shutil.copytree(bag, copy, ignore=shutil.ignore_patterns('metadata.yaml'))
            info = reindex(copy)
        except (BagError, OSError):
            return 0
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    return counts.get(topic, 0)


def wait_on_disk(bag, topic, count, timeout=30.0):
    """Wait until ``count`` messages of ``topic`` are on disk; return the last count."""
    last = [0]

    def enough():
        last[0] = on_disk(bag, topic)
        return last[0] >= count
    wait_for(enough, timeout, interval=0.25)
    return last[0]
