"""Command lines of recorder and bag_player (Jazzy ros2 bag flags) and QoS override files."""
from ppts_teleop.nodes.bag_play_args import parse_args as parse_play
from ppts_teleop.nodes.bag_qos import load_qos_overrides
from ppts_teleop.nodes.recorder import parse_args as parse_record

import pytest
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy


def test_record_flags():
    opts = parse_record(['--topics', '/a', '/b', '-s', 'sqlite3', '-o', 'out', '-b', '1000',
                         '-d', '2.5', '--compression-mode', 'file', '--compression-format',
                         'zstd', '--use-sim-time', '--start-paused', '--node-name', 'r2'])
    assert opts.topics == ['/a', '/b'] and opts.storage == 'sqlite3' and opts.output == 'out'
    assert (opts.max_bag_size, opts.max_bag_duration) == (1000, 2.5)
    assert opts.compression_mode == 'file' and opts.use_sim_time and opts.start_paused
    assert opts.node_name == 'r2'
    opts = parse_record(['-a', '--exclude-topics', '/x', '--exclude-regex', '^/y'])
    assert opts.all and opts.exclude_topics == {'/x'} and opts.exclude.pattern == '^/y'
    assert parse_record(['/legacy']).topics == ['/legacy']      # deprecated positional form


@pytest.mark.parametrize('argv', [[], ['--exclude-topics', '/x', '--topics', '/a'],
                                  ['--all', '--compression-format', 'zstd'],
                                  ['--all', '-e', '(']])
def test_record_refuses_inconsistent_flags(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        parse_record(argv)
    assert exit_info.value.code == 2


def test_play_flags():
    opts = parse_play(['bag', '-r', '2', '-l', '--clock', '--start-offset', '1', '-d', '0.5',
                       '--topics', '/a', '-x', 'b$', '--exclude-topics', '/c', '-m',
                       '/a:=/z', '-p', '--playback-duration', '3', '--playback-until-sec',
                       '12.5', '--read-ahead-queue-size', '10', '--disable-keyboard-controls'])
    assert (opts.rate, opts.loop, opts.clock_hz, opts.start_offset, opts.delay) == \
        (2.0, True, 40.0, 1.0, 0.5)
    assert opts.topics == ['/a'] and opts.exclude_regex == 'b$' and opts.exclude_topics == ['/c']
    assert opts.remap == ['/a:=/z'] and opts.start_paused and not opts.keyboard
    assert opts.playback_duration == 3.0 and opts.playback_until_ns == 12_500_000_000
    assert parse_play(['bag', '--playback-until-nsec', '7']).playback_until_ns == 7
    with pytest.raises(SystemExit):
        parse_play(['bag', '--playback-until-sec', '1', '--playback-until-nsec', '1'])
    with pytest.raises(SystemExit):
        parse_play(['bag', '-m', 'nonsense'])


def test_qos_override_file(tmp_path):
    path = tmp_path / 'qos.yaml'
    path.write_text('/a:\n  reliability: best_effort\n  durability: transient_local\n'
                    '  depth: 3\n  deadline: {sec: 1, nsec: 5}\n')
    profile = load_qos_overrides(path)['/a']
    assert profile.reliability == ReliabilityPolicy.BEST_EFFORT
    assert profile.durability == DurabilityPolicy.TRANSIENT_LOCAL and profile.depth == 3
    assert profile.deadline.nanoseconds == 1_000_000_005
    path.write_text('/a:\n  reliability: sometimes\n')
    with pytest.raises(ValueError, match='unknown reliability'):
        load_qos_overrides(path)
    path.write_text('/a:\n  colour: red\n')
    with pytest.raises(ValueError, match="unexpected key 'colour'"):
        load_qos_overrides(path)
    assert load_qos_overrides('') == {}
