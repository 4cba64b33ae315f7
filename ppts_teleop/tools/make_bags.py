"""
``python -m ppts_teleop.tools.make_bags``: record the operator sessions shipped in ``bags/``.

For each session: the two simulated haptic devices run with the session's parameters and the
recorder writes their topics (the operator bag, ``bags/<name>``); then the reference outputs of
the remote side are made next to it, in ``bags/<name>.reference/``:

- ``graph/``: a bag of the remote's outputs (effort commands, controller state, trigger events,
  summary) when the operator bag is played on bag time (``bag_player --clock``) into the real
  node graph: master and relay on bag time (``use_sim_time``), the SCARA (remote and plant in
  one process) in real time on its own clock, as a robot runs when an operator session is
  replayed into it (a 1 kHz loop cannot follow a /clock topic: see docs/bags.md);
- ``replay.npz`` and ``replay_summary.json``: the deterministic replay of the same bag.

``--metadata-only`` rewrites the ``metadata.yaml`` of every shipped bag folder in the current
metadata version (storage files, hence content and references, unchanged).
"""
import argparse
import json
from pathlib import Path
import shutil
import sys
import tempfile
import time

from ppts_teleop.core.bags import upgrade_metadata
from ppts_teleop.tools.launcher import config_file, Graph
from ppts_teleop.tools.replay import replay, write
from ppts_teleop.tools.teleop_demo import BACKGROUND

HAND_TOPICS = ['/haptic/left/pose', '/haptic/right/pose']
REMOTE_TOPICS = ['/effort_controller/commands', '/remote/controller_state',
                 '/remote/trigger_events', '/remote/summary']

# name -> (seconds, parameters of both hands, parameters of the left hand only)
SESSIONS = {
    'circle_steady': (12.0, {}, {}),
    'circle_fast_tremor': (10.0, {'period': 2.5, 'speed_variation': 0.3,
                                  'speed_variation_freq': 0.8, 'tremor_amplitude': 0.0012,
                                  'noise_std': 0.0008}, {}),
    'hand_dropout': (12.0, {}, {'dropouts': [4.0, 7.0]}),
}


def record_operator(name, seconds, both, left, out, logs):
    """Record the two devices' topics for ``seconds`` into the bag ``out``."""
    graph = Graph(logs / f'{name}_operator')
    graph.start('recorder', [*HAND_TOPICS, '-o', out, '-s', 'mcap'])
    time.sleep(2.0)
    for side in ('left', 'right'):
        params = {'side': side, **both, **(left if side == 'left' else {})}
        graph.start('haptic_device', name=f'haptic_{side}',
                    params_files=[config_file('haptic_device.yaml')], params=params)
    time.sleep(seconds)
    statuses = graph.stop(['haptic_left', 'haptic_right'])
    statuses.update(graph.stop(['recorder']))
    return statuses


def play_into_graph(bag, out, logs, clock_hz=200):
    """
    Play ``bag`` on bag time into the node graph and record the remote's outputs in ``out``.

    Returns the exit statuses of the processes.
    """
    graph = Graph(logs)
    sim = {'use_sim_time': True}
    graph.start('recorder', [*REMOTE_TOPICS, '-o', out, '-s', 'mcap'], nice=BACKGROUND)
    graph.start('remote_composed', params_files=[config_file('remote.yaml'),
                                                 config_file('scara_sim.yaml')])
    graph.start('relay', params_files=[config_file('relay.yaml')], params=sim, nice=BACKGROUND)
    graph.start('master', params_files=[config_file('master.yaml')], params=sim,
                nice=BACKGROUND)
    time.sleep(3.0)
    player = graph.start('bag_player', [bag, '--clock', str(clock_hz)], nice=BACKGROUND)
    deadline = time.monotonic() + 120.0
    while player.alive() and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(0.5)
    statuses = graph.stop([p.name for p in graph.processes if p.name != 'recorder'])
    statuses.update(graph.stop(['recorder']))
    return statuses


def main(argv=None):
    """Record every session (or those named) into ``--dir`` (default ``bags``)."""
    parser = argparse.ArgumentParser(prog='make_bags', description=__doc__.splitlines()[0])
    parser.add_argument('names', nargs='*', default=list(SESSIONS))
    parser.add_argument('--dir', default='bags')
    parser.add_argument('--references-only', action='store_true',
                        help='keep the operator bags, make the reference outputs again')
    parser.add_argument('--metadata-only', action='store_true',
                        help='only rewrite metadata.yaml of the bags there (current version)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    root = Path(args.dir)
    if args.metadata_only:
        for meta in sorted(root.glob('**/metadata.yaml')):
            info = upgrade_metadata(meta.parent)
            print(f'[make_bags] {meta.parent}: metadata version {info["version"]}')
        return 0
    logs = Path(tempfile.mkdtemp(prefix='make_bags_'))
    for name in args.names:
        seconds, both, left = SESSIONS[name]
        bag = root / name
        ref = root / f'{name}.reference'
        if not args.references_only:
            shutil.rmtree(bag, ignore_errors=True)
            print(f'[make_bags] {name}: recording {seconds} s of operator motion', flush=True)
            print('  ', record_operator(name, seconds, both, left, bag, logs))
        shutil.rmtree(ref, ignore_errors=True)
        ref.mkdir(parents=True)
        print(f'[make_bags] {name}: playing into the node graph', flush=True)
        print('  ', play_into_graph(bag, ref / 'graph', logs / f'{name}_graph'))
        result = replay(bag)
        write(result, ref)
        (ref / 'summary.json').rename(ref / 'replay_summary.json')
        print(f'[make_bags] {name}: replay', json.dumps(
            {k: result.summary[k] for k in ('commands_sent', 'control_periods',
                                            'z1_max_after_T', 'constraint_violations')}))
    print(f'[make_bags] logs in {logs}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
