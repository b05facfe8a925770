"""A learning run on robots that speak ROS 2, end to end, with fake epuck_ros2 drivers.

Two fake drivers (tests/fake_ros_driver.py: Range per sensor from a 2D arena, Twist
integrated into the pose, Odometry and a motion-capture PoseStamped) stand in for two
e-puck2s; ``pose_adapter`` gathers their tracker topics into /tracking/poses;
``run_swarm.sh --world hardware --robots-file robots.yaml`` with ``backend: ros`` entries
starts one ``ros_robot`` adapter per robot (no serial port) and the learners: the smoke
configuration's learning, final-pool re-test and final test, through the adapters.
"""
from __future__ import annotations

import json
import re
import subprocess
import time
import sys
from pathlib import Path

import yaml

import helpers

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / 'scripts' / 'run_swarm.sh'
SMOKE = ROOT / 'configs' / 'smoke.yaml'
FAKE = ROOT / 'tests' / 'fake_ros_driver.py'
POSE_ADAPTER = ROOT / 'ros2_ws' / 'install' / 'hw_bridge' / 'lib' / 'hw_bridge' / 'pose_adapter'
STARTS = [(0.3, 0.3, 0.0), (0.7, 0.7, 3.14)]


def _records(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def test_two_robots_learn_through_ros_driver_adapters(tmp_path, ros_env, ros_process):
    fakes = []
    for k, (x, y, theta) in enumerate(STARTS):
        fakes.append(ros_process(helpers.python_argv(
            FAKE, '--namespace', f'/epuck{k}', '--robot', f'robot_{k}', '--x', str(x),
            '--y', str(y), '--theta', str(theta)), name=f'fake_{k}'))
    for proc in fakes:
        proc.wait_for_output('driver in /epuck. up', timeout=60)
    robots_file = tmp_path / 'robots.yaml'
    robots_file.write_text(yaml.safe_dump({'robots': [
        {'name': f'robot_{k}', 'backend': 'ros', 'namespace': f'/epuck{k}',
         'driver': 'epuck_ros2'} for k in range(2)]}))
    out = tmp_path / 'run'
    run = subprocess.Popen(['bash', str(RUN), '--config', str(SMOKE), '--robots', '2',
                            '--out', str(out), '--world', 'hardware',
                            '--robots-file', str(robots_file),
                            '--domain-id', ros_env['ROS_DOMAIN_ID'],
                            '--set', 'arena.profile=epuck',
                            '--set', 'optimiser.neighbourhood=radius',
                            '--set', 'learning.neighbourhood_radius=5.0'],
                           env=dict(ros_env, FASTDDS_BUILTIN_TRANSPORTS='UDPv4'),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # The tracking host's pose adapter tags the poses with the run's track keys: it starts
    # once the launcher has written its key file (learners drop untagged poses).
    tracker_keys = out / 'keys' / 'tracker.keys'
    deadline = time.monotonic() + 120
    while not tracker_keys.exists() and run.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    ros_process([str(POSE_ADAPTER), '--ros-args', '-p', 'num_robots:=2',
                 '-p', 'topic_pattern:=/tracker/{robot}/pose',
                 '-p', f'keys_file:={tracker_keys}'], name='pose_adapter')
    stdout, stderr = run.communicate(timeout=900)
    res = subprocess.CompletedProcess(run.args, run.returncode, stdout, stderr)
    assert res.returncode == 0, res.stdout + res.stderr
    # The adapters were started, without a serial port.
    for k in range(2):
        log = (out / 'logs' / f'hw_bridge_robot_{k}.log').read_text()
        assert f'driver epuck_ros2 in /epuck{k}' in log, log

    summary = json.loads((out / 'summary.json').read_text())
    assert summary['complete'] is True and summary['robots_failed'] == []
    assert summary['config']['world'] == 'hardware' and summary['iterations_completed'] == 2
    assert summary['final_evaluation']['runs'] == 3
    assert 0.0 <= summary['final_evaluation']['mean'] <= 1.0
    # Robot time (steps x control period; the stamps are wall-clock) is at most the run's
    # wall time: a real robot does not run faster than real time.
    assert 0.0 < summary['sim_time_s'] <= summary['wall_time_s'], summary
    for k in range(2):
        recs = _records(out / f'robot_{k}.jsonl')
        its = [r for r in recs if r['type'] == 'iteration']
        assert [r['iteration'] for r in its] == [0, 1]
        # Poses came from the drivers' tracker topic: the other robot is a neighbour.
        assert all(len(r['neighbours']) == 1 for r in its)
        assert [r['type'] for r in recs].count('final') == 1
        assert all(0.0 <= f <= 1.0 for r in its for f in r['fitness_samples'])

    # The robots were driven, and stopped when the adapters exited.
    for k, proc in enumerate(fakes):
        proc.stop()
        text = proc.log_path.read_text()
        m = re.search(r'fake driver exits: (\d+) twists, last \(([^)]*)\), pose '
                      r'\(([-\d.]+), ([-\d.]+)', text)
        assert m, text
        assert int(m.group(1)) > 100
        assert m.group(2) == '0.0, 0.0'
        moved = abs(float(m.group(3)) - STARTS[k][0]) + abs(float(m.group(4)) - STARTS[k][1])
        assert moved > 0.01
    print(res.stdout, file=sys.stderr)
