"""What the bag command lines share: argument types and the one-line error exit."""
import argparse
import re
import signal
import sys
from typing import Callable, TypeVar

from ppts_teleop.core.bags import BagError

__all__ = ['regex_arg', 'run_or_exit']

T = TypeVar('T')


def regex_arg(text: str) -> str:
    """Return ``text`` if it is a valid regular expression (an argparse ``type``)."""
    try:
        re.compile(text)
    except re.error as exc:
        raise argparse.ArgumentTypeError(f'invalid regular expression {text!r}: {exc}')
    return text


def run_or_exit(action: Callable[[], T]) -> T:
    """
    Return ``action()``; exit 1 with one ``[ERROR]`` line on a BagError, 0 on Ctrl-C.

    Once it has returned, a late Ctrl-C changes nothing (SIGINT is ignored from then on).
    """
    try:
        result = action()
    except BagError as exc:
        print(f'[ERROR] {exc}', file=sys.stderr, flush=True)
        sys.exit(1)
    except KeyboardInterrupt:
        sys.exit(0)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return result
