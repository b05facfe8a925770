"""Sim-to-real hand-over (Di Mario section 4.9) end to end, with fake robots on ptys.

A short simulated run leaves checkpoints; ``run_swarm.sh --resume SIM --out HW --world
hardware`` continues the same pool on three fake Khepera III robots (one hw_bridge
each, wall-clock time), with this test standing in for the overhead tracker.
"""
from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / 'scripts' / 'run_swarm.sh'
SMOKE = ROOT / 'configs' / 'smoke.yaml'


def _records(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def test_simulation_pool_continues_on_fake_robots(tmp_path, ros_env, ros_process, rclpy_context):
    sim, hw = tmp_path / 'sim', tmp_path / 'hw'
    common = ['--set', 'optimiser.neighbourhood=radius', '--set', 'learning.neighbourhood_radius=5.0']
    res = subprocess.run(['bash', str(RUN), '--config', str(SMOKE), '--out', str(sim),
                          '--in-process', *common], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr

    robots = []
    for k in range(3):
        link = tmp_path / f'robot_{k}.tty'
        proc = ros_process([sys.executable, '-m', 'hw_bridge.fake_robot', '--backend', 'khepera3',
                            '--link', str(link), '--ir', ','.join(['40'] * 9)],
                           name=f'fake_{k}')
        proc.wait_for_output(r'/dev/|tty', timeout=30)
        robots.append({'name': f'robot_{k}', 'backend': 'khepera3', 'port': str(link),
                       'firmware': 3.0})
    robots_file = tmp_path / 'robots.yaml'
    robots_file.write_text(yaml.safe_dump({'robots': robots}))

    # Stand-in for the overhead camera: fixed poses on /tracking/poses at 10 Hz.
    from rclpy.node import Node
    from swarm_msgs.msg import RobotPose2D, TrackedPoses

    from swarm_pso_node.ros.qos import TRACKING_QOS
    node = Node('tracker_stand_in', context=rclpy_context)
    pub = node.create_publisher(TrackedPoses, '/tracking/poses', TRACKING_QOS)
    stop = threading.Event()

    from swarm_pso_node import keyring, links
    from swarm_pso_node.ros.cdr import stamp_of
    tracker_keys = hw / 'keys' / 'tracker.keys'     # the launcher writes it at start
    session = keyring.new_session()

    def track() -> None:
        tracks = None
        while not stop.is_set():
            if tracks is None and tracker_keys.exists():
                ring = keyring.load(tracker_keys, 'tracker')
                tracks = [ring.track(f'robot_{k}') for k in range(3)]
            msg = TrackedPoses()
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.header.frame_id = 'arena'
            msg.poses = [RobotPose2D(name=f'robot_{k}', x=0.3 * k, y=0.0, theta=0.0)
                         for k in range(3)]
            if tracks is not None:      # tagged as a tracking host does (learners drop others)
                msg.session = list(session)
                msg.tags = list(links.poses_tags(tracks, session, links.poses_bytes(
                    stamp_of(msg.header.stamp), [p.name for p in msg.poses],
                    [(p.x, p.y, p.theta) for p in msg.poses])))
            pub.publish(msg)
            time.sleep(0.1)
    tracker = threading.Thread(target=track, daemon=True)
    tracker.start()
    try:
        res = subprocess.run(['bash', str(RUN), '--resume', str(sim), '--out', str(hw),
                              '--world', 'hardware', '--robots-file', str(robots_file),
                              '--domain-id', ros_env['ROS_DOMAIN_ID'],
                              '--set', 'learning.iterations=3', '--set', 'learning.final_runs=3'],
                             env=dict(ros_env, FASTDDS_BUILTIN_TRANSPORTS='UDPv4'),
                             capture_output=True, text=True, timeout=300)
    finally:
        stop.set()
        tracker.join()
        node.destroy_node()
    assert res.returncode == 0, res.stdout + res.stderr

    sim_last = {k: [r for r in _records(sim / f'robot_{k}.jsonl') if r['type'] == 'iteration'][-1]
                for k in range(3)}
    for k in range(3):
        recs = _records(hw / f'robot_{k}.jsonl')
        its = [r for r in recs if r['type'] == 'iteration']
        # The pool came over: iteration 2 follows the simulated 0 and 1, as a new incarnation.
        assert [r['iteration'] for r in its] == [2] and its[0]['epoch'] == 1
        # Personal bests are re-evaluated on the robot before they are trusted (pso_nr):
        # every particle's best keeps its simulated samples and gains a real one.
        for p_sim, p_hw in zip(sim_last[k]['particles'], its[0]['particles']):
            if p_hw['pbest_id'] == p_sim['pbest_id']:
                assert p_hw['pbest_n'] > p_sim['pbest_n']
        assert len(its[0]['fitness_samples']) == 4
        # The tracker stand-in made everyone a neighbour (radius 5 m).
        assert len(its[0]['neighbours']) == 2
        assert [r['type'] for r in recs].count('final') == 1
    summary = json.loads((hw / 'summary.json').read_text())
    assert summary['robots_failed'] == [] and summary['config']['world'] == 'hardware'
