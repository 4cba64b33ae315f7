"""
Two network namespaces joined by a veth pair: the operator station and the robot on one box.

:class:`Link` makes ``<name>_op`` and ``<name>_rb`` with ``iproute2`` (``ip netns``, ``ip link``),
one veth end in each, private test addresses (:data:`ADDRESSES`, used only inside these
namespaces) and loopback up, and deletes both on :meth:`Link.close` (the veth goes with them).
Nothing is routed to any other network. Needs root (CAP_SYS_ADMIN and CAP_NET_ADMIN).
"""
import ctypes
import json
import os
from pathlib import Path
import shutil
import signal
import socket
import subprocess
import sys
import time

__all__ = ['Link', 'NamespaceError', 'not_permitted', 'sniff', 'ADDRESSES', 'PREFIX_LEN']

# A private range, inside the two namespaces only.
ADDRESSES = {'operator': '10.213.13.1', 'robot': '10.213.13.2'}
PREFIX_LEN = 24
_SUFFIX = {'operator': 'op', 'robot': 'rb'}
_CLONE_NEWNET = 0x40000000


class NamespaceError(RuntimeError):
    """A namespace or veth command failed."""


def _ip(*args, check=True):
    proc = subprocess.run(['ip', *args], capture_output=True, text=True)
    if check and proc.returncode != 0:
        msg = f"ip {' '.join(args)} failed: {proc.stderr.strip() or proc.returncode}"
        raise NamespaceError(msg)
    return proc


def not_permitted():
    """Return why network namespaces cannot be made here (one line), or None if they can."""
    if shutil.which('ip') is None:
        return 'the ip command (iproute2) is not installed'
    if os.geteuid() != 0:
        return 'network namespaces need root (ip netns add)'
    probe = f'ppts_probe{os.getpid() % 100000}'
    proc = _ip('netns', 'add', probe, check=False)
    if proc.returncode != 0:
        return f'ip netns add is not permitted here: {proc.stderr.strip()}'
    _ip('netns', 'del', probe, check=False)
    return None


class Link:
    """Operator and robot namespaces joined by one veth pair; a context manager."""

    def __init__(self, name=None):
        """Name the namespaces ``<name>_op``, ``<name>_rb`` (default from the process id)."""
        name = name or f'ppts{os.getpid() % 100000}'
        self.name = name
        self.netns = {side: f'{name}_{s}' for side, s in _SUFFIX.items()}
        # Interface names are at most 15 characters.
        self.veth = {side: f'{name[:11]}v{s}'[:15] for side, s in _SUFFIX.items()}
        self.address = dict(ADDRESSES)
        self._made = []
        self._home = None

    def create(self):
        """Make both namespaces and the veth pair; on any failure undo what was made."""
        try:
            for side, ns in self.netns.items():
                _ip('netns', 'add', ns)
                self._made.append(ns)
                _ip('-n', ns, 'link', 'set', 'lo', 'up')
            op, rb = self.veth['operator'], self.veth['robot']
            _ip('-n', self.netns['operator'], 'link', 'add', op, 'type', 'veth', 'peer', 'name',
                rb, 'netns', self.netns['robot'])
            for side, ns in self.netns.items():
                dev = self.veth[side]
                _ip('-n', ns, 'addr', 'add', f'{self.address[side]}/{PREFIX_LEN}', 'dev', dev)
                _ip('-n', ns, 'link', 'set', dev, 'up')
            self._wait_up()
        except BaseException:
            self.close()
            raise
        return self

    def _wait_up(self, timeout=10.0):
        """Wait until both veth ends are up (Fast DDS announces the interfaces up at start)."""
        deadline = time.monotonic() + timeout
        while True:
            states = {side: _ip('-n', ns, '-o', 'link', 'show', 'dev', self.veth[side]).stdout
                      for side, ns in self.netns.items()}
            if all('state UP' in line for line in states.values()):
                return
            if time.monotonic() > deadline:
                raise NamespaceError(f'veth pair not up after {timeout} s: {states}')
            time.sleep(0.05)

    def close(self):
        """Delete the namespaces made (idempotent); the veth pair goes with them."""
        self.leave()
        while self._made:
            _ip('netns', 'del', self._made.pop(), check=False)

    def __enter__(self):
        """Create the link (see :meth:`create`)."""
        return self.create()

    def __exit__(self, *exc):
        """Delete the link (see :meth:`close`)."""
        self.close()

    def exec_prefix(self, side):
        """Command prefix that runs a program in ``side``'s namespace."""
        return ['ip', 'netns', 'exec', self.netns[side]]

    def counters(self, side):
        """
        Return {rx_bytes, tx_bytes, rx_packets, tx_packets} of ``side``'s veth end.

        Read from ``/sys/class/net/<veth>/statistics`` inside the namespace.
        """
        keys = ('rx_bytes', 'tx_bytes', 'rx_packets', 'tx_packets')
        folder = f'/sys/class/net/{self.veth[side]}/statistics'
        proc = subprocess.run([*self.exec_prefix(side), 'cat',
                               *(f'{folder}/{k}' for k in keys)],
                              capture_output=True, text=True, check=True)
        return dict(zip(keys, map(int, proc.stdout.split())))

    def enter(self, side):
        """Move the calling thread into ``side``'s namespace (threads started later follow)."""
        libc = ctypes.CDLL(None, use_errno=True)
        if self._home is None:
            self._home = os.open('/proc/self/ns/net', os.O_RDONLY)
        fd = os.open(Path('/var/run/netns') / self.netns[side], os.O_RDONLY)
        try:
            if libc.setns(fd, _CLONE_NEWNET) != 0:
                err = ctypes.get_errno()
                raise NamespaceError(f'setns into {self.netns[side]}: {os.strerror(err)}')
        finally:
            os.close(fd)

    def leave(self):
        """Move the calling thread back to the namespace it had before :meth:`enter`."""
        if self._home is not None:
            ctypes.CDLL(None, use_errno=True).setns(self._home, _CLONE_NEWNET)
            os.close(self._home)
            self._home = None


def sniff(iface, seconds, patterns=()):
    """
    Capture the frames on ``iface`` for ``seconds`` or until SIGINT (AF_PACKET socket, root).

    Return {frames, bytes, udp_frames, multicast: {'protocol:group:port': frames}, hits:
    {pattern: frames containing it}} (patterns: bytes; protocol 17 is UDP, 2 IGMP).
    Run inside the interface's namespace (``ip netns exec NS python -m ...netns sniff``).
    """
    eth_p_all = 0x0003
    hits = dict.fromkeys(patterns, 0)
    frames = size = udp = 0
    multicast = {}
    with socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(eth_p_all)) as sock:
        sock.bind((iface, 0))
        sock.settimeout(0.1)
        end = time.monotonic() + seconds
        try:
            while time.monotonic() < end:
                try:
                    frame = sock.recv(65535)
                except socket.timeout:
                    continue
                frames += 1
                size += len(frame)
                udp += frame[12:14] == b'\x08\x00' and frame[23] == 17  # IPv4, UDP
                if frame[:3] == b'\x01\x00\x5e':  # IPv4 multicast: protocol:group:port
                    key = f'{frame[23]}:{socket.inet_ntoa(frame[30:34])}:' \
                        f"{int.from_bytes(frame[36:38], 'big')}"
                    multicast[key] = multicast.get(key, 0) + 1
                for p in patterns:
                    hits[p] += p in frame
        except KeyboardInterrupt:  # SIGINT ends the capture early
            pass
    return {'frames': frames, 'bytes': size, 'udp_frames': udp, 'multicast': multicast,
            'hits': hits}


def main(argv=None):
    """``python -m ppts_teleop.tools.netns sniff IFACE SECONDS [PATTERN...]``: JSON on stdout."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) < 3 or argv[0] != 'sniff':
        print(main.__doc__, file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, signal.default_int_handler)  # SIGTERM ends it as SIGINT does
    signal.signal(signal.SIGINT, signal.default_int_handler)
    found = sniff(argv[1], float(argv[2]), [p.encode() for p in argv[3:]])
    found['hits'] = {p.decode(): n for p, n in found['hits'].items()}
    print(json.dumps(found))
    return 0


if __name__ == '__main__':
    sys.exit(main())
