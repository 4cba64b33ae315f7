"""clock_timer: one callback per expiry of a simulated-time timer under the EventsExecutor."""
from ppts_teleop.nodes.clock_timer import ClockTimer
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
