"""Ctrl-C for batch tools: exit status 0, also when a library swallows the KeyboardInterrupt."""
import os
import signal
import sys
import threading

__all__ = ['exit_zero_on_interrupt']


def exit_zero_on_interrupt(grace: float = 3.0) -> None:
    """
    Make SIGINT raise KeyboardInterrupt, and end the process with 0 if it lives on.

    A KeyboardInterrupt raised inside a ctypes callback (numba writing its cache, for one) is
    printed and dropped by Python, so the tool would run on. ``grace`` seconds after the
    signal, a tool that has not ended by itself is ended with exit status 0.
    """
    def on_sigint(signum, frame):
        timer = threading.Timer(grace, _leave)
        timer.daemon = True
        timer.start()
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_sigint)


def _leave() -> None:
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)
