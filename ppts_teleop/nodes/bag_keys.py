"""
Keyboard controls of the bag tools on a terminal (as rosbag2's): keys call actions.

Only when stdin is a terminal; the terminal is put in cbreak mode (no echo, no line buffering)
while the controls run and restored on :meth:`Keyboard.stop`. Keys: ``' '`` (space),
``'right'``, ``'up'``, ``'down'`` and plain characters.
"""
import os
import select
import sys
import threading

__all__ = ['Keyboard']

_ESCAPES = {'[C': 'right', '[D': 'left', '[A': 'up', '[B': 'down'}


class Keyboard:
    """A thread that maps keys read from a terminal to actions (key name -> callable)."""

    def __init__(self, actions, stream):
        import termios
        import tty
        self.actions = dict(actions)
        self._fd = stream.fileno()
        self._saved = termios.tcgetattr(self._fd)
        tty.setcbreak(self._fd)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='keyboard', daemon=True)
        self._thread.start()

    @classmethod
    def start(cls, actions, stream=None):
        """Start the controls when ``stream`` (default stdin) is a terminal; else None."""
        stream = sys.stdin if stream is None else stream
        try:
            if not stream.isatty():
                return None
            return cls(actions, stream)
        except (OSError, ValueError, ImportError):
            return None

    def _read(self):
        ready, _, _ = select.select([self._fd], [], [], 0.1)
        return os.read(self._fd, 8).decode(errors='ignore') if ready else ''

    def _run(self):
        while not self._stop.is_set():
            text = self._read()
            while text:
                if text.startswith('\x1b'):
                    key, text = _ESCAPES.get(text[1:3], ''), text[3:]
                else:
                    key, text = text[0], text[1:]
                action = self.actions.get(key)
                if action is not None:
                    action()

    def stop(self):
        """Stop reading and restore the terminal."""
        import termios
        self._stop.set()
        self._thread.join(1.0)
        termios.tcsetattr(self._fd, termios.TCSADRAIN, self._saved)
