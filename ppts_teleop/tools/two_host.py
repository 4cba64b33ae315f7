"""
The teleoperation graph as deployed: operator station and robot on two network stacks.

``teleop_demo --two-host [--tls]`` runs the operator side (both haptic devices, the master, the
0.5 s relay, the recorder and the demo's progress listener) in one network namespace and the
robot side (remote and scara_sim, or remote_composed) in another, joined by a veth pair
(:class:`ppts_teleop.tools.netns.Link`). Fast DDS discovers across it by unicast to initial
peers, from the profiles in ``config/`` (:mod:`ppts_teleop.tools.fastdds_profiles`): plain UDP,
or with ``--tls`` TCPv4 with TLS and certificates made for this run
(:mod:`ppts_teleop.tools.tls_certs`) in a temporary folder, deleted afterwards. The robot's
processes start first and the operator's once they are up, as on real machines.

The demo's report gets ``hosts: 2`` and a ``link`` entry: the bytes that crossed the veth each
way (from ``/sys/class/net/<veth>/statistics``) and their rate over the run (wall clock).
"""
import json
from pathlib import Path
import shutil
import tempfile
import time

from ppts_teleop.tools.fastdds_profiles import PORTS, profile_env, side_of, write_profiles
from ppts_teleop.tools.netns import Link, not_permitted

__all__ = ['run_two_host', 'link_figures', 'TwoHostSetup']

PROGRESS = 'teleop_demo_progress'


class TwoHostSetup:
    """The namespaces, profiles and certificates of one two-host run; a context manager."""

    def __init__(self, tls=False, name=None):
        """Plain UDP link, or TLS with ``tls``; ``name``: see :class:`Link`."""
        self.tls = tls
        self.link = Link(name)
        self.folder = None
        self.profiles = {}
        self.certs = None

    def __enter__(self):
        """Make the namespaces, the certificates and the profiles (a temporary folder)."""
        self.folder = Path(tempfile.mkdtemp(prefix='ppts_two_host_'))
        try:
            self.link.create()
            if self.tls:
                from ppts_teleop.tools.tls_certs import make_certificates
                self.certs = make_certificates(self.folder / 'certs', self.link.address)
            self.profiles = write_profiles(self.folder, self.link.address, self.certs)
        except BaseException:
            self.__exit__()
            raise
        return self

    def __exit__(self, *exc):
        """Delete the namespaces and the temporary folder."""
        self.link.close()
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)

    def profile(self, process):
        """Profile file of ``process`` (the one UDP profile, or its own TLS profile)."""
        if self.tls:
            return self.profiles[process if process in PORTS else PROGRESS]
        return self.profiles['udp']

    def placement(self, process):
        """Command prefix and environment of ``process`` (see launcher.Graph)."""
        side = side_of(process)
        wrap = self.link.exec_prefix('robot') if side == 'robot' else ()
        return wrap, profile_env(self.profile(process))


def link_figures(before, after, seconds, transport, link):
    """Figures of the veth: bytes and packets each way, and bytes per second over ``seconds``."""
    op_b, op_a = before['operator'], after['operator']
    fig = {'transport': transport,
           'addresses': dict(link.address),
           'seconds': seconds,
           'operator_to_robot_bytes': op_a['tx_bytes'] - op_b['tx_bytes'],
           'robot_to_operator_bytes': op_a['rx_bytes'] - op_b['rx_bytes'],
           'operator_to_robot_packets': op_a['tx_packets'] - op_b['tx_packets'],
           'robot_to_operator_packets': op_a['rx_packets'] - op_b['rx_packets']}
    for way in ('operator_to_robot', 'robot_to_operator'):
        fig[f'{way}_bytes_per_s'] = fig[f'{way}_bytes'] / seconds if seconds > 0 else None
    return fig


def _add_to_report(out, fig):
    """Put ``hosts: 2`` and the link figures in summary.json and a section in summary.md."""
    path = out / 'summary.json'
    summary = json.loads(path.read_text())
    summary['hosts'] = 2
    summary['link'] = fig
    summary['link_bytes_per_s'] = (fig['operator_to_robot_bytes_per_s'] or 0.0) + \
        (fig['robot_to_operator_bytes_per_s'] or 0.0)
    path.write_text(json.dumps(summary, indent=2, sort_keys=True))
    md = out / 'summary.md'
    if md.exists():
        over = 'TCPv4 with TLS' if fig['transport'] == 'tls' else 'UDPv4 unicast'
        lines = ['', '## Two hosts', '',
                 'Operator side and robot side in two network namespaces joined by a veth pair '
                 f"({fig['addresses']['operator']} and {fig['addresses']['robot']}); DDS over "
                 f'{over}.', '',
                 '| way | bytes | packets | bytes/s |', '|---|---|---|---|']
        for way, label in (('operator_to_robot', 'operator → robot'),
                           ('robot_to_operator', 'robot → operator')):
            rate = fig[f'{way}_bytes_per_s']
            lines.append(f"| {label} | {fig[f'{way}_bytes']} | {fig[f'{way}_packets']} | "
                         f"{'n/a' if rate is None else f'{rate:.0f}'} |")
        md.write_text(md.read_text() + '\n'.join(lines) + '\n')
    return summary


def run_two_host(args, run):
    """Run the demo (``run(args, placement)``) across two namespaces; return the exit status."""
    import os

    reason = not_permitted()
    if reason:
        print(f'[teleop_demo] two-host run skipped: {reason}')
        return 0
    out = Path(args.out)
    with TwoHostSetup(tls=args.tls) as setup:
        # This process (its progress listener, the processes it starts) joins the operator.
        os.environ.update(profile_env(setup.profile(PROGRESS)))
        setup.link.enter('operator')
        before = {side: setup.link.counters(side) for side in ('operator', 'robot')}
        started, wall_start = time.monotonic(), time.time()
        try:
            status = run(args, setup.placement, robot_first=True)
        finally:
            seconds = time.monotonic() - started
            after = {side: setup.link.counters(side) for side in ('operator', 'robot')}
            setup.link.leave()
        fig = link_figures(before, after, seconds, 'tls' if args.tls else 'udp', setup.link)
    report = out / 'summary.json'
    if report.exists() and report.stat().st_mtime >= wall_start:
        _add_to_report(out, fig)
    print(f"  hosts: 2 ({fig['transport']}); link bytes/s operator->robot "
          f"{fig['operator_to_robot_bytes_per_s']:.0f}, robot->operator "
          f"{fig['robot_to_operator_bytes_per_s']:.0f}")
    return status
