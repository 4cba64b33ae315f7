"""
``replay BAG --out DIR``: an operator bag through the core pipeline on bag time, no DDS.

Reads the hand samples of ``/haptic/left/pose`` and ``/haptic/right/pose`` (header stamps, and
the recorder's receive times as arrivals), runs :class:`~ppts_teleop.core.teleop_pipeline.
TeleopPipeline` with the installed params files (or those of ``--config DIR``) and writes
``DIR/replay.npz`` (the traces) and ``DIR/summary.json`` (the remote's figures). The same bag
gives the same outputs, bit for bit.
"""
import argparse
import json
from pathlib import Path
import sys

import numpy as np

from ppts_teleop.core.bag_io import BagError, BagReader, jazzy_typestore
from ppts_teleop.core.errors import ConfigError
from ppts_teleop.core.teleop_pipeline import HandSample, TeleopPipeline
from ppts_teleop.tools.launcher import config_file, strip_ros_args
from ppts_teleop.tools.params_files import node_params, SCHEMAS

HAND_TOPICS = {'/haptic/left/pose': 'left', '/haptic/right/pose': 'right'}


def hand_samples(bag):
    """Return the hand samples of an operator bag (arrival s, side, stamp s, position m)."""
    store = jazzy_typestore()
    samples = []
    with BagReader(bag) as reader:
        for message in reader.messages(topics=list(HAND_TOPICS)):
            msg = store.deserialize_cdr(message.data, message.msgtype)
            stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            p = msg.pose.position
            samples.append(HandSample(message.timestamp * 1e-9, HAND_TOPICS[message.topic],
                                      stamp, (p.x, p.y, p.z)))
    return samples


def pipeline_params(config_dir=None):
    """(master, relay, remote, scara_sim) typed configs from the params files."""
    def path(name):
        return Path(config_dir) / name if config_dir else config_file(name)

    return tuple(node_params(SCHEMAS[name], path(name)) for name in
                 ('master.yaml', 'relay.yaml', 'remote.yaml', 'scara_sim.yaml'))


def replay(bag, config_dir=None, t_end=None):
    """Run the pipeline on ``bag``; return the ReplayResult."""
    return TeleopPipeline(*pipeline_params(config_dir)).run(hand_samples(bag), t_end=t_end)


def traces(result, decimation=10):
    """Return the arrays to store: per-period traces every ``decimation`` periods, all events."""
    n = len(result.t)
    return {name: (array[::decimation] if len(array) == n else array)
            for name, array in result.arrays().items()}


def write(result, out, decimation=10):
    """Write replay.npz (see :func:`traces`) and summary.json into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out / 'replay.npz', **traces(result, decimation))
    (out / 'summary.json').write_text(json.dumps(result.summary, indent=2, sort_keys=True))


def main(argv=None):
    """Entry point of ``ros2 run ppts_teleop replay``."""
    parser = argparse.ArgumentParser(prog='replay', description=__doc__.splitlines()[0])
    parser.add_argument('bag', help='operator bag (folder with metadata.yaml, or .mcap/.db3)')
    parser.add_argument('--out', default='replay_out', help='output folder')
    parser.add_argument('--config', default=None, help='folder of params files (default: '
                        'the installed share/ppts_teleop/config)')
    parser.add_argument('--t-end', type=float, default=None, help='seconds to simulate')
    args = parser.parse_args(strip_ros_args(sys.argv[1:] if argv is None else argv))
    print(f'[replay] {args.bag} -> {args.out}', flush=True)
    try:
        result = replay(args.bag, args.config, args.t_end)
        write(result, args.out)
    except (BagError, ConfigError, FileNotFoundError) as exc:
        print(f'[ERROR] {exc}', file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt:
        sys.exit(0)
    s = result.summary
    print(f"[replay] {len(result.t)} control periods, {s['commands_sent']} commands, "
          f"|z1| max after T {s['z1_max_after_T']}, violations {s['constraint_violations']}")
    sys.exit(0)
