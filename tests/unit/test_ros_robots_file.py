"""robots.yaml entries for robots with their own ROS 2 driver (``backend: ros``) and the
processes the one description (swarm_bringup/bringup.py) makes of them: run_swarm.sh's
lines, robot.launch.py and the robot compose file."""
from __future__ import annotations

import pytest
import yaml

from hw_bridge.robots_file import load_robots
from swarm_bringup import bringup
from test_bringup import LAUNCH, _compose_argv, _launched

ROBOTS = {'robots': [
    {'name': 'robot_0', 'backend': 'ros', 'namespace': '/epuck0', 'driver': 'epuck_ros2'},
    {'name': 'robot_1', 'backend': 'ros', 'namespace': '/tb3_0', 'driver': 'turtlebot3',
     'cmd_vel_type': 'TwistStamped', 'odom_pose': True, 'odom_origin_x': 0.5},
    {'name': 'robot_2', 'backend': 'epuck', 'port': '/dev/rfcomm0'},
]}


def _write(tmp_path, doc) -> str:
    path = tmp_path / 'robots.yaml'
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def test_ros_entries_start_the_adapter_and_serial_ones_the_bridge(tmp_path, capsys):
    path = _write(tmp_path, ROBOTS)
    assert bringup.main(['shell', '--run-dir', '/r', '--robots', '3', '--world', 'hardware',
                         '--robots-file', path, '--max-clock-skew-s', '5.0']) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ['hw_bridge', 'hw_bridge_robot_0', 'hw_bridge', 'ros_robot']
    args = [set(line.split()[4:]) for line in lines]
    assert {'__ns:=/robot_0', 'backend:=ros', 'driver:=epuck_ros2', 'namespace:=/epuck0',
            'auth:=true', 'max_clock_skew_s:=5.0', 'keys_file:=/r/keys/bridge_robot_0.keys'
            } <= args[0]
    assert 'keys_file:=/r/keys/bridge_robot_2.keys' in args[2]      # each its own file
    assert {'cmd_vel_type:=TwistStamped', 'odom_pose:=True', 'odom_origin_x:=0.5'} <= args[1]
    assert lines[2].split()[:4] == ['hw_bridge', 'hw_bridge_robot_2', 'hw_bridge', 'hw_bridge']
    assert 'port' not in lines[0] and 'port:=/dev/rfcomm0' in lines[2]


@pytest.mark.parametrize('entry, message', [
    ({'backend': 'ros', 'namespace': '/e'}, "robot 0: missing 'driver'"),
    ({'backend': 'ros', 'driver': 'kobuki'}, "unknown driver 'kobuki' (presets: epuck_ros2, "
                                             "turtlebot3)"),
    ({'backend': 'ros', 'driver': 'epuck_ros2', 'port': '/dev/x'},
     "['port'] do not apply to backend 'ros'"),
    ({'backend': 'epuck', 'port': '/dev/x', 'driver': 'epuck_ros2'},
     "['driver'] do not apply to backend 'epuck'"),
    ({'backend': 'epuck'}, "robot 0: missing 'port'"),
])
def test_bad_entries_are_one_line(tmp_path, entry, message):
    with pytest.raises(ValueError, match=message.replace('(', r'\(').replace(')', r'\)')
                       .replace('[', r'\[').replace(']', r'\]')):
        load_robots(_write(tmp_path, {'robots': [{'name': 'robot_0', **entry}]}), 1)


def test_robot_launch_with_backend_ros_starts_the_descriptions_adapter(monkeypatch):
    nodes = _launched(LAUNCH / 'robot.launch.py', monkeypatch, robot='robot_0', backend='ros',
                      driver='epuck_ros2', namespace='/epuck0')
    expected = bringup.robot_host('/runs/current', 'robot_0', [
        ('backend', 'ros'), ('driver', 'epuck_ros2'), ('namespace', '/epuck0')])
    assert expected[0].executable == 'ros_robot'
    assert [(n.kwargs['package'], n.kwargs['executable'], n.kwargs['ros_arguments'])
            for n in nodes] == [(p.package, p.executable, p.ros_arguments()) for p in expected]


def test_robot_compose_file_has_the_descriptions_adapter():
    robot = _compose_argv('docker/compose.robot.yaml')
    adapter, learner = bringup.robot_host(bringup.CONTAINER_RUN_DIR, '${ROBOT_NAME:-robot_0}',
                                          bringup.ROBOT_ROS_PARAMS)
    assert robot['ros_robot'] == adapter.ros2_run() and robot['learner_ros'] == learner.ros2_run()
    assert robot['ros_robot'][:4] == ['ros2', 'run', 'hw_bridge', 'ros_robot']
