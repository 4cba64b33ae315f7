"""
Two hosts: network namespaces, the Fast DDS profiles, the TLS link, the demo across them.

Needs root (network namespaces); skipped with the reason where they are not permitted. Every
namespace made is deleted, also when a test fails (context managers, checked at the end).
"""
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import xml.etree.ElementTree as ET

import harness
from ppts_teleop.tools.fastdds_profiles import (PORTS, profile_env, tls_profile, udp_profile,
                                                write_profiles)
from ppts_teleop.tools.netns import Link, NamespaceError, not_permitted
from ppts_teleop.tools.tls_certs import make_certificates
from ppts_teleop.tools.two_host import TwoHostSetup

import pytest

NS = '{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}'
PEER = Path(__file__).resolve().parent / 'two_host_peer.py'
MARKER = 'ppts-command-7f3a9c'  # frame_id of the test commands: the plain CDR payload has it
FIRST_MESSAGE = 20.0  # s from the publisher's start to the listener's first message (_exchange)
ADDRESSES = {'operator': '10.213.13.1', 'robot': '10.213.13.2'}
REASON = not_permitted()
needs_netns = pytest.mark.skipif(REASON is not None, reason=f'two hosts: {REASON}')


def _namespaces():
    out = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True).stdout
    return {line.split()[0] for line in out.splitlines() if line.strip()}


def _peers(path):
    """Return the initial peers of a profile: (kind, address, physical port or None)."""
    peers = ET.parse(path).getroot().find(f'.//{NS}initialPeersList')
    return [(loc[0].tag.replace(NS, ''), loc[0].findtext(f'{NS}address'),
             loc[0].findtext(f'{NS}physical_port')) for loc in peers]


def test_profiles(tmp_path):
    """
    UDP: both hosts as initial peers, no built-in (multicast, shared memory) transport.

    TLS: robot processes listen on their own port and connect to no one; operator processes
    listen on none and connect to every robot port; each side has its own certificate.
    """
    certs = make_certificates(tmp_path / 'certs', ADDRESSES)
    profiles = write_profiles(tmp_path, ADDRESSES, certs)
    udp = ET.parse(profiles['udp']).getroot()
    assert udp.findtext(f'.//{NS}useBuiltinTransports') == 'false'
    assert [t.text for t in udp.iter(f'{NS}type')] == ['UDPv4']
    assert _peers(profiles['udp']) == [('udpv4', a, None) for a in ADDRESSES.values()]
    assert not list(udp.iter(f'{NS}metatrafficMulticastLocatorList'))
    robot_ports = sorted({p for n, p in PORTS.items() if p is not None})
    assert robot_ports == [7610, 7611]
    for process in PORTS:
        root = ET.parse(profiles[process]).getroot()
        side = 'operator' if PORTS[process] is None else 'robot'
        ports = [int(p.text) for p in root.iter(f'{NS}port')]
        tcp_peers = [(a, int(p)) for kind, a, p in _peers(profiles[process]) if kind == 'tcpv4']
        assert ports == ([] if side == 'operator' else [PORTS[process]]), process
        assert tcp_peers == ([] if side == 'robot'
                             else [(ADDRESSES['robot'], p) for p in robot_ports]), process
        assert root.findtext(f'.//{NS}cert_chain_file') == str(certs.cert(side).resolve())
        assert root.findtext(f'.//{NS}verify_file') == str(certs.ca.resolve())
        modes = {v.text for v in root.iter(f'{NS}verify')}
        assert modes == {'VERIFY_PEER', 'VERIFY_FAIL_IF_NO_PEER_CERT'}
    assert (certs.key('robot').stat().st_mode & 0o077) == 0
    remote = tls_profile(tmp_path / 'far.xml', 'remote', ADDRESSES, certs, local=False)
    assert [t.text for t in ET.parse(remote).getroot().iter(f'{NS}type')] == ['TCPv4']


@needs_netns
def test_link_made_and_removed():
    """Two namespaces joined by a veth with the two addresses; all gone after close."""
    before = _namespaces()
    link = Link(f'pptst{os.getpid() % 10000}')
    with link:
        assert set(link.netns.values()) <= _namespaces()
        for side, ns in link.netns.items():
            addr = subprocess.run(['ip', '-n', ns, '-4', '-o', 'addr', 'show', 'dev',
                                   link.veth[side]], capture_output=True, text=True).stdout
            assert f'{ADDRESSES[side]}/24' in addr
            assert set(link.counters(side)) == {'rx_bytes', 'tx_bytes', 'rx_packets',
                                                'tx_packets'}
        # A second link of the same name fails and undoes what it made, not the first one's.
        with pytest.raises(NamespaceError):
            Link(link.name).create()
        assert set(link.netns.values()) <= _namespaces()
    assert _namespaces() == before


class _Peer:
    """A process in one side's namespace; its output lines are collected as they come."""

    def __init__(self, setup, side, args, profile, name):
        env = {**os.environ, **profile_env(profile)}
        self.name = name
        self.lines = []
        self.proc = subprocess.Popen(
            [*setup.link.exec_prefix(side), sys.executable, *map(str, args)], env=env,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line.rstrip('\n'))

    def wait_for(self, text, timeout):
        """Wait until a line contains ``text`` (True) or ``timeout`` s pass (False)."""
        def seen():
            return any(text in line for line in self.lines)
        harness.wait_for(lambda: seen() or not self._reader.is_alive(), timeout)
        return seen()

    def result(self, timeout, stop=False):
        """Return the JSON of the last line (after SIGTERM if ``stop``)."""
        if stop and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        self.proc.wait(timeout=timeout)
        self._reader.join(timeout=5)
        for line in reversed(self.lines):
            if line.startswith('{'):
                return json.loads(line)
        raise AssertionError(f'{self.name} printed no result:\n' + '\n'.join(self.lines[-20:]))

    def kill(self):
        """Kill the process if it still runs."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def _sockets(setup):
    """TCP sockets of both sides (who is connected, what waits in a queue), for a failure."""
    tables = []
    for side in ('operator', 'robot'):
        table = subprocess.run([*setup.link.exec_prefix(side), 'ss', '-tanpi'],
                               capture_output=True, text=True)
        tables.append(f'--- {side} ---\n{table.stdout}{table.stderr}')
    return '\n'.join(tables)


def _exchange(setup, tmp_path, rogue_profile=None, profiles=None, count=50, timeout=60):
    """
    Publish commands on the operator side; listen on the robot side; capture the veth.

    The listener starts first and the others once its participant is up: a TCP client that
    connects while a listener is still starting can be left unmatched for good (Fast DDS 2.14
    opens the listening port before the participant's logical ports, docs/deployment.md). A
    publisher whose first connection was still left unmatched (no message at the listener in
    FIRST_MESSAGE s; seen once in a CI run: its one TCP connection closed, never retried) is
    started once more, a new connection, as an operator restarts a node; ``seen`` counts it
    (``publisher_restarts``). The uncertified peer must have been refused at the TLS
    handshake before it is stopped.
    """
    pub_profile, sub_profile = profiles or (setup.profile('relay'), setup.profile('remote'))
    peers = []
    try:
        sniff = _Peer(setup, 'robot', ['-m', 'ppts_teleop.tools.netns', 'sniff',
                                       setup.link.veth['robot'], 120, MARKER, 'PoseStamped'],
                      setup.profile('remote'), 'sniffer')
        peers.append(sniff)
        legit = _Peer(setup, 'robot', [PEER, 'sub', count, timeout], sub_profile, 'listener')
        peers.append(legit)
        assert legit.wait_for('"ready"', 60), 'listener never came up:\n' + '\n'.join(legit.lines)
        pub = _Peer(setup, 'operator', [PEER, 'pub', MARKER], pub_profile, 'publisher')
        peers.append(pub)
        rogue = None if rogue_profile is None else _Peer(
            setup, 'robot', [PEER, 'sub', 10 ** 9, 120], rogue_profile, 'uncertified')
        peers.append(rogue)
        restarts = 0
        if not legit.wait_for('"first"', FIRST_MESSAGE) and legit.proc.poll() is None:
            restarts += 1
            pub.kill()
            pub = _Peer(setup, 'operator', [PEER, 'pub', MARKER], pub_profile, 'publisher again')
            peers.append(pub)
        received = legit.result(timeout + 30)
        if rogue is not None:
            rogue.wait_for('Handshake failed', 30)
        report = _sockets(setup) if received['received'] < count else ''
        denied = None if rogue is None else rogue.result(15, stop=True)
        seen = sniff.result(15, stop=True)
        alive = pub.proc.poll() is None
    finally:
        for peer in peers:
            if peer is not None:
                peer.kill()
        with open(tmp_path / f'peers_{setup.tls}_{count}.log', 'w') as log:
            for peer in filter(None, peers):
                log.write(f'=== {peer.name} (exit {peer.proc.returncode})\n')
                log.write('\n'.join(peer.lines) + '\n')
    if report:
        print(report)
        for peer in filter(None, peers):
            print(f'=== {peer.name}', *peer.lines[-15:], sep='\n')
    assert alive, 'the publisher ended early:\n' + '\n'.join(pub.lines)
    refused = None if rogue is None else any('Handshake failed' in line for line in rogue.lines)
    return received, denied, {**seen, 'refused': refused, 'publisher_restarts': restarts}


@needs_netns
@pytest.mark.slow
@pytest.mark.ros
def test_tls_link_hides_commands_and_refuses_a_peer_without_certificate(tmp_path):
    """
    Over TLS the certified listener gets the commands, the uncertified one none.

    The uncertified participant runs where a machine on the network would be (TCP only, no
    loopback path) with a certificate from another CA. On the veth the plain run shows the
    commands' CDR payload (the frame_id string, the type name in discovery); the TLS run none,
    and no UDP at all. The plain run discovers by its initial peers only (wrong peers: nothing).
    """
    before = _namespaces()
    with TwoHostSetup(tls=False, name=f'pptsu{os.getpid() % 10000}') as plain:
        received, _, seen = _exchange(plain, tmp_path)
        # Unicast only: with initial peers that are not the hosts, nobody is discovered.
        wrong = udp_profile(plain.folder / 'wrong.xml', ['10.213.13.77'])
        unmatched, _, _ = _exchange(plain, tmp_path, profiles=(wrong, wrong), count=1,
                                    timeout=10)
    assert received == {'received': 50, 'frame_ids': [MARKER]}
    assert seen['hits'][MARKER] > 0 and seen['hits']['PoseStamped'] > 0
    assert unmatched == {'received': 0, 'frame_ids': []}

    with TwoHostSetup(tls=True, name=f'pptss{os.getpid() % 10000}') as tls:
        rogue_certs = make_certificates(tls.folder / 'rogue')
        rogue = tls_profile(tls.folder / 'rogue.xml', 'rogue', tls.link.address, rogue_certs,
                            side='operator', local=False)
        received, denied, seen = _exchange(tls, tmp_path, rogue)
    assert received == {'received': 50, 'frame_ids': [MARKER]}
    assert denied == {'received': 0, 'frame_ids': []}
    assert seen['refused']  # it did try: its handshake failed (the certificate check)
    assert seen['frames'] > 50 and seen['bytes'] > 50 * 60  # the commands did cross the veth
    assert seen['hits'] == {MARKER: 0, 'PoseStamped': 0}
    assert seen['udp_frames'] == 0  # discovery too went through TLS
    assert _namespaces() == before


@needs_netns
@pytest.mark.slow
@pytest.mark.ros
def test_two_host_demo_over_tls(tmp_path):
    """
    A short demo across the TLS link: report with hosts 2, the link's bytes, the figures.

    The guarantee figures (constraint violations, z1 after T) are reported, not asserted: the
    separate layout runs on the wall clock, and on a starved machine (a shared 2-core CI box
    with TLS on top) late control periods do violate the constraint; the lockstep layouts'
    tests (test_bag_graph, test/nodes/test_remote.py, test/faults) assert them.
    """
    before = _namespaces()
    out = tmp_path / 'report'
    proc = harness.NodeProcess('teleop_demo', args=['--two-host', '--tls', '--out', out,
                                                    '--duration', '8', '--quiet'])
    status = proc.wait(240)
    assert status == 0, proc.output()
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['hosts'] == 2
    link = summary['link']
    assert link['transport'] == 'tls'
    assert link['operator_to_robot_bytes'] > 0 and link['robot_to_operator_bytes'] > 0
    assert summary['link_bytes_per_s'] > 0
    assert set(summary['exit_statuses'].values()) == {0}
    assert summary['relay_delay_samples'] > 0 and summary['commands_sent'] > 0
    assert isinstance(summary['constraint_violations'], int) and 'z1_max_after_T' in summary
    assert '## Two hosts' in (out / 'summary.md').read_text()
    assert _namespaces() == before
