"""The bag format of scripts/ros2 bag (tools/ros2cli/bag.py), without ROS in the loop:
ros2msg schemas from the .msg files, the rosbag2 directory layout, info and reading."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

import helpers
from swarm_bringup.ros2cli import bag as bagmod
from swarm_bringup.ros2cli.common import ToolError

MSGS = helpers.REPO_ROOT / 'msgs' / 'msg'


def test_schema_is_the_msg_file_then_each_dependency_once() -> None:
    text = bagmod.message_definition('swarm_msgs/msg/PersonalBests')
    parts = text.split(bagmod.DELIMITER + '\n')
    assert parts[0] == (MSGS / 'PersonalBests.msg').read_text().rstrip('\n') + '\n'
    names = [p.splitlines()[0] for p in parts[1:]]
    assert sorted(names) == ['MSG: builtin_interfaces/msg/Time', 'MSG: std_msgs/msg/Header',
                             'MSG: swarm_msgs/msg/Candidate']
    candidate = next(p for p in parts[1:] if p.startswith('MSG: swarm_msgs/msg/Candidate'))
    assert candidate.split('\n', 1)[1].rstrip('\n') == \
        (MSGS / 'Candidate.msg').read_text().rstrip('\n')


def test_field_types_skip_primitives_bounds_and_constants() -> None:
    text = ('int32 A=1\nstring<=8 name\nfloat64[3] xyz\nuint8[<=4] b\nHeader2 local\n'
            'geometry_msgs/Twist twist  # comment\n# std_msgs/Header commented\n')
    assert bagmod._field_types(text, 'pkg') == ['pkg/msg/Header2', 'geometry_msgs/msg/Twist']


def test_unknown_type_is_a_clear_error() -> None:
    with pytest.raises(ToolError, match='no .msg definition of nope_msgs/msg/Nothing'):
        bagmod.message_definition('nope_msgs/msg/Nothing')


def test_written_bag_reads_back_with_info_and_order(tmp_path: Path) -> None:
    bag = tmp_path / 'b'
    writer = bagmod.BagWriter(bag)
    clock = writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock')
    writer.add_topic('/never', 'std_msgs/msg/String')          # no message: not in the bag
    status = writer.add_topic('/robot_0/status', 'swarm_msgs/msg/LearnerStatus', 'qos: x')
    t0 = 1_700_000_000_000_000_000
    for k in range(5):
        writer.write(clock, bytes([k]), t0 + k * 1000)
    writer.write(status, b'\x00\x01', t0 + 2500)
    writer.close()
    assert sorted(p.name for p in bag.iterdir()) == ['b_0.mcap', 'metadata.yaml']
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['message_count'] == 6 and meta['duration'] == {'nanoseconds': 4000}
    assert [t['topic_metadata']['name'] for t in meta['topics_with_message_count']] == \
        ['/clock', '/robot_0/status']

    info = bagmod.read_info(bag)
    assert [(t.name, t.type, t.count) for t in info.topics] == [
        ('/clock', 'rosgraph_msgs/msg/Clock', 5),
        ('/robot_0/status', 'swarm_msgs/msg/LearnerStatus', 1)]
    assert info.topics[1].qos == 'qos: x'
    assert (info.start_ns, info.end_ns) == (t0, t0 + 4000)
    text = bagmod.format_info(info).splitlines()
    assert text[0] == '' and text[1] == 'Files:             b_0.mcap'
    assert 'Messages:          6' in text and 'Storage id:        mcap' in text
    assert 'Topic information: Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 5 | ' \
        'Serialization Format: cdr' in text
    assert bagmod.read_info(bag / 'b_0.mcap').message_count == 6       # a file works too

    got = [(topic, stamp - t0, data) for topic, _, stamp, data in bagmod.iter_messages(bag)]
    assert got[2] == ('/clock', 2000, b'\x02') and got[3] == ('/robot_0/status', 2500,
                                                              b'\x00\x01')
    assert [d for t, _, d in got if t == '/clock'] == [bytes([k]) for k in range(5)]


def test_output_folder_must_not_exist(tmp_path: Path) -> None:
    (tmp_path / 'taken').mkdir()
    with pytest.raises(ToolError, match='already exists'):
        bagmod.BagWriter(tmp_path / 'taken')


def test_missing_bag_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ToolError, match='no bag at'):
        bagmod.read_info(tmp_path / 'nothing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(ToolError, match='holds no .mcap file'):
        bagmod.read_info(tmp_path / 'empty')
