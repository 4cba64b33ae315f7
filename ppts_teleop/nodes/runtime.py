"""
Process entry points for nodes: one executor, clean stops, optional CPU scheduling.

Every executable spins its nodes here. The executor is rclpy's ``EventsExecutor`` (half or less
of the CPU of ``SingleThreadedExecutor`` per message, docs/performance.md); the environment
variable ``PPTS_EXECUTOR`` = ``events`` (default), ``single`` or ``multi`` chooses it.

Stopping: SIGINT and SIGTERM set a flag (Python handlers; rclpy installs none) and complete the
stop future the executor spins on, so the spin returns after the callback that is running; the
nodes are destroyed; the exit status is 0 and a second signal during the clean-up or the
interpreter's exit is ignored. The future matters: ``EventsExecutor`` ends a timed spin only
when its event queue is empty at the deadline, so a process that never catches up (a busy
machine, a flood of messages) would otherwise never look at the flag again
(docs/reliability.md). ``EventsExecutor.spin()`` itself never returns on a signal, hence the
loop of bounded ``spin_until_future_complete`` slices.

Scheduling, generic parameters of every node (read-only, applied to all threads of the process
once the nodes exist; the process-wide result is the last node's non-default value):
``cpu_affinity`` (CPU ids, unset = all), ``nice`` (0 = unchanged) and ``realtime_priority``
(1..99: SCHED_FIFO at that priority, 0 = off). What the system refuses is reported in one
warning and the node runs on with the default scheduling.

Pacing: the nodes' wall-clock periods (nodes/clock_timer.py) are run by the spin loop itself
between the executor's callbacks, which waits for them in ``spin_once`` up to the next period's
point: one thread hop less per period than the executor's timer (docs/performance.md, phase 10).
Not with ``PPTS_EXECUTOR`` = ``multi`` (its callbacks run beside the loop) and not on simulated
time: those periods stay rcl timers. A wake-up is the dearest thing a period does (about 50 us
of CPU on a 2-core virtual machine, docs/performance.md, phase 11): the loop blocks once per
period, and it asks the context and the clocks (``ClockTimer.check_clock``) once per
``SPIN_SLICE``, not on every pass.

Profiling: with ``PPTS_PROFILE`` = a folder, the spin (every callback) runs under cProfile on
the spinning thread's CPU time and the statistics go to ``<folder>/<node>-<pid>.prof`` at the
stop (docs/performance.md).
"""
import cProfile
import os
import signal
import sys
import time

from ppts_teleop.core.errors import ConfigError
from ppts_teleop.nodes.clock_timer import clock_timers

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

EXECUTORS = ('events', 'single', 'multi')
EXECUTOR_ENV = 'PPTS_EXECUTOR'
SPIN_SLICE = 0.1  # s: longest time between two checks of the stop flag
SPIN_SLICE_NS = int(SPIN_SLICE * 1e9)
PROFILE_ENV = 'PPTS_PROFILE'

__all__ = ['EXECUTORS', 'EXECUTOR_ENV', 'apply_scheduling', 'exit_with', 'make_executor',
           'run_node', 'run_nodes', 'scheduling_params']


def executor_kind(multithreaded=False):
    """Return the executor chosen by ``PPTS_EXECUTOR`` (``multithreaded`` forces 'multi')."""
    if multithreaded:
        return 'multi'
    kind = os.environ.get(EXECUTOR_ENV, 'events').strip().lower() or 'events'
    if kind not in EXECUTORS:
        raise ConfigError(f'{EXECUTOR_ENV}={kind!r}: must be one of {list(EXECUTORS)}')
    return kind


def make_executor(kind):
    """Build the executor ``kind`` ('events', 'single' or 'multi') on the default context."""
    if kind == 'events':
        from rclpy.experimental.events_executor import EventsExecutor
        return EventsExecutor()
    return MultiThreadedExecutor() if kind == 'multi' else SingleThreadedExecutor()


class _StopFuture(Future):
    """
    The spin's stop condition, completed from a signal handler.

    rclpy's ``Future`` guards its state with a non-reentrant lock, and a Python signal handler
    runs between two bytecodes of the main thread, which may hold that lock at that moment; a
    helper thread completing it instead waits seconds for the GIL on a busy spin (measured).
    Here the state is one flag and a list, each changed in one bytecode.
    """

    def __init__(self):
        super().__init__()
        self._stopped = False
        self._waiting = []

    def done(self):
        return self._stopped

    def add_done_callback(self, callback):
        self._waiting.append(callback)
        if self._stopped:
            callback(self)

    def remove_done_callback(self, callback):
        try:
            self._waiting.remove(callback)
        except ValueError:
            return False
        return True

    def complete(self):
        """Mark done and call the waiting callbacks (the executor's own: they end its spin)."""
        self._stopped = True
        for callback in list(self._waiting):
            callback(self)


class _StopFlag:
    """
    SIGINT/SIGTERM handler: the first signal asks for a stop, later ones are ignored.

    Before the spin loop runs (nodes still being built) the first signal raises
    KeyboardInterrupt, so that a slow constructor is interrupted too. The stop completes
    :attr:`future`, the condition the executor spins on.
    """

    def __init__(self):
        self.requested = False
        self.raise_on_signal = True
        self.future = _StopFuture()

    def install(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self)

    def request(self):
        """Ask for the stop."""
        self.requested = True
        self.future.complete()

    def __call__(self, signum, frame):
        first = not self.requested
        self.request()
        if first and self.raise_on_signal:
            self.raise_on_signal = False
            raise KeyboardInterrupt


def scheduling_params(node):
    """Declare the generic scheduling parameters on ``node``; return their values (dict)."""
    from rcl_interfaces.msg import ParameterDescriptor

    def declare(name, value, text):
        if not node.has_parameter(name):
            node.declare_parameter(name, value,
                                   ParameterDescriptor(description=text, read_only=True))
        return node.get_parameter_or(name, Parameter(name, value=[])).value

    return {
        'cpu_affinity': list(declare('cpu_affinity', Parameter.Type.INTEGER_ARRAY,
                                     'CPU ids this process may run on (unset: all)') or []),
        'nice': int(declare('nice', 0, 'niceness of this process, -20..19 (0: unchanged)')),
        'realtime_priority': int(declare('realtime_priority', 0,
                                         'SCHED_FIFO priority 1..99 if permitted (0: off)')),
    }


def _threads():
    """Thread ids of this process (affinity, niceness and policy are per thread on Linux)."""
    try:
        return [int(tid) for tid in os.listdir('/proc/self/task')]
    except OSError:
        return [0]


def apply_scheduling(settings):
    """Apply ``cpu_affinity``, ``nice``, ``realtime_priority`` to every thread; list problems."""
    problems = []
    cpus = settings.get('cpu_affinity') or []
    nice = settings.get('nice', 0)
    rt = settings.get('realtime_priority', 0)
    if not -20 <= nice <= 19:
        problems.append(f'nice {nice} outside -20..19')
        nice = 0
    if rt and not 1 <= rt <= 99:
        problems.append(f'realtime_priority {rt} outside 1..99')
        rt = 0
    for tid in _threads():
        try:
            if cpus:
                os.sched_setaffinity(tid, set(cpus))
        except (OSError, ValueError) as exc:
            problems.append(f'cpu_affinity {cpus}: {exc}')
            cpus = []
        try:
            if nice:
                os.setpriority(os.PRIO_PROCESS, tid, nice)
        except OSError as exc:
            problems.append(f'nice {nice}: {exc}')
            nice = 0
        try:
            if rt:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(rt))
        except (OSError, AttributeError) as exc:
            problems.append(f'realtime_priority {rt} (SCHED_FIFO): {exc}')
            rt = 0
    return problems


def _schedule(nodes):
    settings = {'cpu_affinity': [], 'nice': 0, 'realtime_priority': 0}
    for node in nodes:
        for key, value in scheduling_params(node).items():
            if value:
                settings[key] = value
    if not any(settings.values()):
        return
    problems = apply_scheduling(settings)
    logger = nodes[-1].get_logger() if nodes else None
    if problems and logger is not None:
        logger.warning('scheduling not applied, running with the default: '
                       + '; '.join(problems) + f' (asked: {settings})')
    elif logger is not None:
        logger.info(f'scheduling: {settings}')


def run_nodes(factories, args=None, multithreaded=False, numerics=False):
    """
    Create nodes from ``factories``, spin them in one executor until SIGINT/SIGTERM.

    numerics: load the compiled kernels first (:func:`~ppts_teleop.core.numerics.warm_up`), so
    that the first control periods do not stall on loading them (about 0.5 s here).

    Returns the exit status: 0 after a signal, 2 when a node refuses its parameters (reason
    printed).
    """
    stop = _StopFlag()
    nodes = []
    executor = None
    try:
        kind = executor_kind(multithreaded)
        stop.install()
        if numerics:        # numba's import (0.3-1 s) only in the processes that use it
            from ppts_teleop.core.numerics import compiled_default, warm_up
            if compiled_default():
                warm_up()
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        context = rclpy.get_default_context()
        executor = make_executor(kind)
        for factory in factories:
            nodes.append(factory())
            executor.add_node(nodes[-1])
        _schedule(nodes)
        stop.raise_on_signal = False
        profile_dir = os.environ.get(PROFILE_ENV)
        # CPU time of the spinning thread (callbacks and the executor; not DDS's own threads)
        profiler = cProfile.Profile(time.thread_time) if profile_dir else None
        if profiler is not None:
            profiler.enable()
        paced = [] if kind == 'multi' else [
            timer for node in nodes for timer in clock_timers(node) if timer.can_pace()]
        for timer in paced:
            timer.pace()
        try:
            _spin(executor, stop, context, paced)
        finally:
            if profiler is not None:
                profiler.disable()
                os.makedirs(profile_dir, exist_ok=True)
                profiler.dump_stats(os.path.join(
                    profile_dir, f'{nodes[0].get_name()}-{os.getpid()}.prof'))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ConfigError as exc:
        print(f'[ERROR] invalid configuration: {exc}', file=sys.stderr, flush=True)
        return 2
    except Exception:
        if rclpy.ok() and not stop.requested:
            raise
        # A callback that was publishing when the stop shut the context down: a clean stop.
    finally:
        stop.raise_on_signal = False
        stop.request()
        for node in nodes:
            node.destroy_node()
        if executor is not None:
            executor.shutdown(timeout_sec=0.5)
        rclpy.try_shutdown()
        # Python resets its own handlers to the default (die) while the interpreter exits, but
        # leaves SIG_IGN alone: a late signal during that exit is ignored too.
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
    return 0


def _spin(executor, stop, context, paced):
    """Spin until the stop; run the ``paced`` ClockTimers' due periods first, between callbacks."""
    if not paced:
        while not stop.requested and context.ok():
            executor.spin_until_future_complete(stop.future, timeout_sec=SPIN_SLICE)
        return
    checked = -SPIN_SLICE_NS
    while not stop.requested:
        if time.monotonic_ns() - checked >= SPIN_SLICE_NS:   # once a slice: 2-4 us of locks
            if not context.ok():
                break
            for timer in paced:
                timer.check_clock()
            checked = time.monotonic_ns()
        wait = SPIN_SLICE_NS
        for timer in paced:
            left = timer.run_if_due()
            if left < wait:
                wait = left
        if wait > 0:       # serve one callback, or sleep, until the next period is due
            executor.spin_once(timeout_sec=wait * 1e-9)


def run_node(factory, args=None, numerics=False):
    """Spin the single node made by ``factory``: see :func:`run_nodes`."""
    return run_nodes([factory], args=args, numerics=numerics)


def exit_with(code):
    """Leave the process with ``code`` (used by ``main()`` functions)."""
    sys.exit(code)
