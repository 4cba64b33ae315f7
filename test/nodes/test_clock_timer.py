"""clock_timer: one callback per expiry under the EventsExecutor; paced by the spin loop."""
import time

from ppts_teleop.nodes import runtime
from ppts_teleop.nodes.clock_timer import clock_timers, ClockTimer
import pytest
import rclpy
from rclpy.context import Context
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.time import Time

PERIOD_NS = 5_000_000
T0_NS = 100 * 10 ** 9
STEPS = 40


def run_steps(guarded, last_step_ns=0, then_ns=()):
    """
    Step a 5 ms timer's simulated clock by one period from inside each callback.

    A jump of the clock while the executor's next timer re-scan is queued is the case that
    queues a second dispatch of one expiry (clock_timer.py): here it happens at every step, on
    one thread, with no wall-clock timing in it. The clock stops after ``STEPS`` steps and the
    executor is spun on until its queue is empty. ``last_step_ns``: the last callback moves the
    clock on by this much (less than a period: the clock has moved since the due run, as the
    wall clock has); then the clock is set to each of ``then_ns`` (ns after the last instant)
    and spun. Return the callbacks' clock readings (ms after 100 s; fractions kept) and the
    ClockTimer (None when ``guarded`` is False).
    """
    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = Node('clock_timer_test', context=context)
        clock = node.get_clock()
        clock._set_ros_time_is_active(True)   # what use_sim_time's time source does

        def set_time(ns):
            clock.set_ros_time_override(Time(nanoseconds=ns, clock_type=clock.clock_type))

        set_time(T0_NS)
        seen = []

        def tick():
            ns = clock.now().nanoseconds
            seen.append((ns - T0_NS) / 1_000_000)
            if len(seen) < STEPS:
                set_time(ns + PERIOD_NS)
            elif len(seen) == STEPS and last_step_ns:
                set_time(ns + last_step_ns)

        timer = ClockTimer(node, PERIOD_NS * 1e-9, tick) if guarded else \
            node.create_timer(PERIOD_NS * 1e-9, tick)
        executor = EventsExecutor(context=context)
        executor.add_node(node)
        executor.spin_once(timeout_sec=0.05)
        set_time(T0_NS + PERIOD_NS)
        for _ in range(4 * STEPS):
            executor.spin_once(timeout_sec=0.01)
        for ns in then_ns:
            set_time(T0_NS + STEPS * PERIOD_NS + ns)
            for _ in range(20):
                executor.spin_once(timeout_sec=0.01)
        executor.shutdown()
        node.destroy_node()
        return seen, timer if guarded else None
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.ros
def test_rclpy_timer_repeats_an_instant_when_the_clock_jumps_during_a_dispatch():
    # the defect ClockTimer is for, in the pinned rclpy: the clock stands at 200 ms after the
    # last step, and the plain timer's callback runs there more than once
    seen, _ = run_steps(guarded=False)
    assert seen[:STEPS] == [5 * (k + 1) for k in range(STEPS)]
    assert seen.count(5 * STEPS) > 1, seen


@pytest.mark.ros
def test_clock_timer_runs_once_per_instant_and_counts_the_undue_dispatches():
    seen, timer = run_steps(guarded=True)
    assert seen == [5 * (k + 1) for k in range(STEPS)]      # every instant once, none lost
    assert timer.undue >= 1


@pytest.mark.ros
def test_an_undue_dispatch_after_the_clock_moved_on_keeps_the_timer_grid():
    # The last callback moves the clock on by 2 ms (less than the 5 ms period) before the
    # undue dispatches run, as the wall clock moves on by a callback's length. A plain reset
    # there would put the next call 5 ms after that (207 ms), off the timer's grid. The timer
    # keeps its grid, and no tick is lost: one callback at each 5 ms point after 200 ms.
    later = [5_000_000 * k for k in range(1, 21)]                     # 205, 210, ..., 300 ms
    seen, timer = run_steps(guarded=True, last_step_ns=2_000_000, then_ns=later)
    assert timer.undue >= 1
    assert seen == [5 * (k + 1) for k in range(STEPS + 20)], seen


class _Paced:
    """A ClockTimer paced on a node whose clock the test sets (ROS time override)."""

    def __init__(self, period_ns=PERIOD_NS):
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node('paced_test', context=self.context)
        self.clock = self.node.get_clock()
        self.clock._set_ros_time_is_active(True)
        self.set_time(0)
        self.calls = []
        self.timer = ClockTimer(self.node, period_ns * 1e-9,
                                lambda: self.calls.append(self.now_ms()))

    def set_time(self, ns_after_t0):
        self.clock.set_ros_time_override(
            Time(nanoseconds=T0_NS + ns_after_t0, clock_type=self.clock.clock_type))

    def now_ms(self):
        return (self.clock.now().nanoseconds - T0_NS) / 1e6

    def close(self):
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def paced():
    made = _Paced()
    yield made
    made.close()


@pytest.mark.ros
def test_a_paced_timer_keeps_the_timers_grid_skips_missed_points_and_regrids_on_a_jump_back(
        paced):
    assert paced.timer.can_pace() is False     # its node clock is simulated: stays a timer
    assert clock_timers(paced.node) == [paced.timer]
    paced.timer.pace()
    assert paced.timer.timer is None and list(paced.node.timers) == []   # rcl timer gone
    paced.set_time(4_900_000)
    assert paced.timer.run_if_due() == 100_000 and paced.calls == []   # ns to the first point
    paced.set_time(5_000_000)
    assert paced.timer.run_if_due() == 0 and paced.calls == [5.0]      # on the timer's grid
    paced.set_time(17_000_000)                      # 15 ms passed late: one call, 10 ms skipped
    assert paced.timer.run_if_due() == 0 and paced.calls == [5.0, 17.0]
    assert paced.timer.run_if_due() == 3_000_000                        # next point: 20 ms
    paced.set_time(20_000_000)
    assert paced.timer.run_if_due() == 0 and paced.calls[-1] == 20.0
    paced.set_time(1_000_000)                       # the clock went back 19 ms
    assert paced.timer.run_if_due() == PERIOD_NS and paced.timer.regrids == 1
    paced.set_time(6_000_000)
    assert paced.timer.run_if_due() == 0 and paced.calls[-1] == 6.0
    assert len(paced.calls) == 4
    assert paced.timer.counts() == {'timer_undue': 0, 'timer_regrids': 1}   # on /diagnostics


class _SleepingExecutor:
    """spin_once moves the test's clock on by its timeout (a sleep) and records it."""

    def __init__(self, paced, stop_after):
        self.paced, self.stop_after, self.waits = paced, stop_after, []

    def spin_once(self, timeout_sec):
        self.waits.append(round(timeout_sec * 1e9))
        self.paced.set_time(self.paced.clock.now().nanoseconds - T0_NS + round(timeout_sec * 1e9))
        if len(self.waits) >= self.stop_after:
            self.stop.requested = True


@pytest.mark.ros
def test_the_spin_loop_runs_each_due_period_and_sleeps_in_spin_once_to_the_next(paced):
    paced.timer.pace()
    executor = _SleepingExecutor(paced, stop_after=20)
    executor.stop = runtime._StopFlag()
    runtime._spin(executor, executor.stop, paced.context, [paced.timer])
    # 20 sleeps of a period each, a call after each but the last (the stop came in it)
    assert executor.waits == [PERIOD_NS] * 20
    assert paced.calls == [5.0 * k for k in range(1, 20)]      # every point once, on time


class _CountedContext:
    """A context whose ``ok()`` calls are counted; ``ok_until`` calls say True, then False."""

    def __init__(self, ok_until=10 ** 9):
        self.calls, self.ok_until = 0, ok_until

    def ok(self):
        self.calls += 1
        return self.calls <= self.ok_until


@pytest.mark.ros
def test_the_spin_loop_asks_the_context_once_a_slice_and_stops_when_it_is_shut_down(paced):
    paced.timer.pace()
    executor = _SleepingExecutor(paced, stop_after=40)
    executor.stop = runtime._StopFlag()
    context = _CountedContext()
    started = time.monotonic_ns()
    runtime._spin(executor, executor.stop, context, [paced.timer])
    elapsed = time.monotonic_ns() - started
    assert len(executor.waits) == 40 and len(paced.calls) == 39     # 79 passes of the loop
    assert 1 <= context.calls <= 1 + elapsed // runtime.SPIN_SLICE_NS  # not one per pass
    executor = _SleepingExecutor(paced, stop_after=10 ** 6)
    executor.stop = runtime._StopFlag()
    runtime._spin(executor, executor.stop, _CountedContext(ok_until=0), [paced.timer])
    assert executor.waits == []                  # shut down: the loop ends at its first check


@pytest.mark.ros
def test_a_paced_timer_reads_the_wall_clock_directly_until_its_clock_turns_simulated():
    made = _Paced()
    try:
        made.clock._set_ros_time_is_active(False)          # the wall clock
        made.node.destroy_timer(made.timer.timer)
        made.timer = ClockTimer(made.node, PERIOD_NS * 1e-9,
                                lambda: made.calls.append(made.now_ms()))
        made.timer.pace()
        assert made.timer._now_ns is time.time_ns        # no rclpy Time per reading
        assert 0 < made.timer.run_if_due() <= PERIOD_NS   # the grid's next point, wall time
        made.clock._set_ros_time_is_active(True)           # use_sim_time turned on, running
        made.set_time(0)
        executor = _SleepingExecutor(made, stop_after=3)
        executor.stop = runtime._StopFlag()
        runtime._spin(executor, executor.stop, made.context, [made.timer])
        # the loop's check found the simulated clock: the grid restarted on it, the calls
        # followed it
        assert made.timer._now_ns is not time.time_ns and made.timer.regrids == 1
        assert made.calls == [5.0, 10.0]
    finally:
        made.close()
