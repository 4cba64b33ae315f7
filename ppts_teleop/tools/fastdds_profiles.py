"""
Fast DDS XML profiles of a two-host run, made from the ones in ``config/``.

``config/fastdds_two_host_udp.xml`` (plain UDP unicast) serves every participant; only its
initial peers (the two hosts' addresses) change. ``config/fastdds_two_host_tls.xml`` (loopback UDP
within a machine, TCPv4 with TLS between the machines) gets its side's certificate files; a
robot participant its listening port (:data:`PORTS`), an operator participant the robot's ports
as initial peers.

``python -m ppts_teleop.tools.fastdds_profiles --operator A --robot B --out DIR [--certs]``
writes ``DIR/udp.xml``, ``DIR/tls_<process>.xml`` and, with ``--certs``, a CA and the two
sides' certificates into ``DIR/certs`` (docs/deployment.md).
"""
import argparse
from pathlib import Path
import xml.etree.ElementTree as ET

__all__ = ['PORTS', 'SIDE', 'udp_profile', 'tls_profile', 'tls_peers', 'write_profiles',
           'template', 'profile_env']

NS = 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'
ET.register_namespace('', NS)

# Processes of the graph; the robot's have a TCP listening port (remote_composed replaces
# remote and scara_sim, never both). The progress listener is the demo's own participant.
PORTS = {'remote': 7610, 'remote_composed': 7610, 'scara_sim': 7611,
         'relay': None, 'master': None, 'haptic_left': None, 'haptic_right': None,
         'recorder': None, 'teleop_demo_progress': None}
SIDE = {'remote': 'robot', 'remote_composed': 'robot', 'scara_sim': 'robot'}


def side_of(process):
    """Side (``operator`` or ``robot``) a process of the graph runs on."""
    return SIDE.get(process, 'operator')


def template(name):
    """Path of a profile in the package's installed (or source) ``config/`` folder."""
    here = Path(__file__).resolve()
    candidates = [here.parents[2] / 'config' / name]
    try:
        from ppts_teleop.tools.launcher import config_file
        candidates.insert(0, config_file(name))
    except FileNotFoundError:
        pass
    for path in candidates:
        if Path(path).is_file():
            return Path(path)
    raise FileNotFoundError(f'Fast DDS profile {name} not found in config/')


def _q(tag):
    return f'{{{NS}}}{tag}'


def _find(root, tag):
    found = root.find(f'.//{_q(tag)}')
    if found is None:
        raise ValueError(f'profile has no <{tag}>')
    return found


def _set_peers(root, locators):
    """Replace the initial peers (none: no <builtin> list, since an empty one is an error)."""
    rtps = _find(root, 'rtps')
    builtin = rtps.find(_q('builtin'))
    if builtin is None:
        builtin = ET.SubElement(rtps, _q('builtin'))
    peers = builtin.find(_q('initialPeersList'))
    if peers is None:
        peers = ET.SubElement(builtin, _q('initialPeersList'))
    for child in list(peers):
        peers.remove(child)
    if not locators:
        builtin.remove(peers)
        if not len(builtin):
            rtps.remove(builtin)
    for kind, fields in locators:
        loc = ET.SubElement(ET.SubElement(peers, _q('locator')), _q(kind))
        for tag, value in fields:
            ET.SubElement(loc, _q(tag)).text = str(value)


def _write(tree, path):
    ET.indent(tree, space='  ')
    tree.write(path, encoding='UTF-8', xml_declaration=True)
    return Path(path)


def _drop_local_udp(root):
    """Remove the UDPv4 transport (descriptor and its use) from a profile."""
    for descriptors in root.iter(_q('transport_descriptors')):
        for d in list(descriptors):
            if d.find(_q('type')).text == 'UDPv4':
                descriptors.remove(d)
                for used in root.iter(_q('userTransports')):
                    for t in list(used):
                        if t.text == d.find(_q('transport_id')).text:
                            used.remove(t)


def udp_profile(path, addresses):
    """Write the plain UDP profile with ``addresses`` (both hosts) as initial peers."""
    tree = ET.parse(template('fastdds_two_host_udp.xml'))
    _set_peers(tree.getroot(), [('udpv4', [('address', a)]) for a in addresses])
    return _write(tree, path)


def tls_peers(side, addresses, ports=None):
    """
    TCP initial peers (address, port) of a participant on ``side``.

    The operator's participants connect to every robot participant; the robot's connect to
    none (they listen). ``addresses``: {side: address}; ``ports``: default :data:`PORTS`.
    """
    if side == 'robot':
        return []
    ports = PORTS if ports is None else ports
    return sorted({(addresses['robot'], q) for p, q in ports.items()
                   if side_of(p) == 'robot'}, key=lambda peer: peer[1])


def tls_profile(path, process, addresses, certs, side=None, port=None, local=True):
    """
    Write the TLS profile of ``process`` (its side's certificate, port and peers).

    ``certs``: a :class:`ppts_teleop.tools.tls_certs.Certificates`. A robot participant listens
    on ``port`` (default its :data:`PORTS` entry); an operator participant listens on none.
    ``local=False`` drops the loopback UDP transport (a participant on another machine).
    """
    side = side or side_of(process)
    tree = ET.parse(template('fastdds_two_host_tls.xml'))
    root = tree.getroot()
    if not local:
        _drop_local_udp(root)
    tcp = [d for d in root.iter(_q('transport_descriptor'))
           if d.find(_q('type')).text == 'TCPv4'][0]
    listening = tcp.find(_q('listening_ports'))
    if side == 'robot':
        listening.find(_q('port')).text = str(PORTS[process] if port is None else port)
    else:
        tcp.remove(listening)
    _find(root, 'private_key_file').text = str(Path(certs.key(side)).resolve())
    _find(root, 'cert_chain_file').text = str(Path(certs.cert(side)).resolve())
    _find(root, 'verify_file').text = str(Path(certs.ca).resolve())
    _set_peers(root, [('udpv4', [('address', '127.0.0.1')])] * local
               + [('tcpv4', [('address', a), ('physical_port', q)])
                  for a, q in tls_peers(side, addresses)])
    return _write(tree, path)


def write_profiles(folder, addresses, certs=None):
    """
    Write ``udp.xml`` and, given ``certs``, the TLS profiles; return {name: path}.

    TLS: ``tls_operator.xml`` serves every operator process, ``tls_<process>.xml`` each robot
    process. Keys: ``udp`` and each process of :data:`PORTS`.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = {'udp': udp_profile(folder / 'udp.xml', [addresses['operator'],
                                                       addresses['robot']])}
    if certs is not None:
        operator = tls_profile(folder / 'tls_operator.xml', 'operator', addresses, certs,
                               side='operator')
        for process in PORTS:
            written[process] = operator if side_of(process) == 'operator' else tls_profile(
                folder / f'tls_{process}.xml', process, addresses, certs)
    return written


def profile_env(path):
    """Environment that makes Fast DDS (2.x and 3.x) load ``path`` as the default profile."""
    return {'FASTRTPS_DEFAULT_PROFILES_FILE': str(path),
            'FASTDDS_DEFAULT_PROFILES_FILE': str(path),
            # Discovery is what the profile says: no localhost-only restriction from rmw.
            'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'ROS_STATIC_PEERS': ''}


def main(argv=None):
    """Write the profiles (and optionally the certificates) for two real machines."""
    parser = argparse.ArgumentParser(prog='fastdds_profiles', description=__doc__.splitlines()[0])
    parser.add_argument('--operator', required=True, help="operator station's IPv4 address")
    parser.add_argument('--robot', required=True, help="robot computer's IPv4 address")
    parser.add_argument('--out', required=True, help='folder for the profiles')
    parser.add_argument('--certs', action='store_true',
                        help='also make a CA and the certificates of both sides in OUT/certs')
    args = parser.parse_args(argv)
    addresses = {'operator': args.operator, 'robot': args.robot}
    certs = None
    if (Path(args.out) / 'certs' / 'ca.pem').exists() and not args.certs:
        from ppts_teleop.tools.tls_certs import Certificates
        certs = Certificates(Path(args.out) / 'certs')
    if args.certs:
        from ppts_teleop.tools.tls_certs import make_certificates
        certs = make_certificates(Path(args.out) / 'certs', addresses, days=365)
    for name, path in write_profiles(args.out, addresses, certs).items():
        print(f'{name}: {path}')


if __name__ == '__main__':
    main()
