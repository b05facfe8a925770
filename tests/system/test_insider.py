"""The insider attack of issue 21 (4): a process holding robot_1's key file (all it can
get: keys/robot_1.keys) signs re-test results and `done` statuses as robot_0 and robot_2,
and messages as robot_1 itself, with a seq near 2**63, while robot_1 lies about the
all-zero controller. Receivers hold only public keys, so what it signs for others does
not verify, and the far-ahead seqs are dropped without advancing any replay window: the
real senders are still heard, the run ends normally and the all-zero controller is not
selected. Everything dropped is counted (the learners' records, the bridge's summary)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from test_run_swarm import (_Pause, _env, _finish, _kill_launchers, _launch,  # noqa: F401
                            _records)

# argv: run folder, iterations. It reads robot_1's own key file only.
INSIDER = r'''
import sys, time
from pathlib import Path
import rclpy
from rclpy.serialization import serialize_message
from swarm_msgs.msg import Candidate, LearnerStatus, PersonalBests
from swarm_pso_node import auth, keyring
from swarm_pso_node.ros.cdr import sign_pbest, sign_status
from swarm_pso_node.ros.qos import PBEST_QOS, PBEST_SUB_QOS, STATUS_QOS
run, iterations = sys.argv[1], int(sys.argv[2])
path = keyring.path_for(run, 'robot_1')
deadline = time.monotonic() + 120
while not path.is_file() and time.monotonic() < deadline:
    time.sleep(0.1)
time.sleep(0.5)
ring = keyring.load(path, 'robot_1')
key = ring.signing_key()
FAR = 2**63 - 10**9
def signer(label, far):
    s = auth.Signer(key, label)
    if far:
        s.last_seq = FAR
    return s
pb_far, pb_now = signer(auth.PBEST, True), signer(auth.PBEST, False)
st_far, st_now = signer(auth.STATUS, True), signer(auth.STATUS, False)
rclpy.init()
node = rclpy.create_node('insider')
pbest = node.create_publisher(PersonalBests, '/swarm/pbest', PBEST_QOS)
status = {k: node.create_publisher(LearnerStatus, f'/robot_{k}/status', STATUS_QOS)
          for k in (0, 2)}
# The all-zero candidates robot_1 (the liar) claims: confirmed in forged re-test results.
claims = {(0, 0)}
def seen(msg):
    for c in msg.candidates:
        if msg.robot == 'robot_1' and not any(c.position):
            claims.add((c.particle, c.born))
node.create_subscription(PersonalBests, '/swarm/pbest', seen, PBEST_SUB_QOS)
def retest(k):
    m = PersonalBests(robot=f'robot_{k}', robot_index=k, iteration=iterations, round=0,
                      final=True)
    m.candidates = [Candidate(particle=p, born=b, is_pbest=False, position=[0.0] * 24,
                              count=5, mean=0.99, m2=0.0) for p, b in sorted(claims)]
    return bytes(serialize_message(m))
done = {k: bytes(serialize_message(LearnerStatus(robot=f'robot_{k}', phase='done')))
        for k in (0, 2)}
# Sending starts once every reader has matched (on a loaded machine discovery can outlast a
# short run): its own, each paused learner's two /swarm/pbest readers (the hot one and the
# catch-up one), and the bridge's on each forged status topic.
deadline = time.monotonic() + 120
while time.monotonic() < deadline and (pbest.get_subscription_count() < 7 or
                                       min(p.get_subscription_count() for p in status.values()) < 1):
    rclpy.spin_once(node, timeout_sec=0.05)
end = time.monotonic() + 600
n = 0
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.02)
    for k in (0, 2):
        pbest.publish(sign_pbest(retest(k), pb_far if n % 2 else pb_now))
        status[k].publish(sign_status(done[k], st_far if n % 2 else st_now))
    pbest.publish(sign_pbest(retest(1), pb_far))        # itself, far ahead
    n += 1
    if n == 20:
        print(f'insider: sending ({pbest.get_subscription_count()} pbest readers)',
              file=sys.stderr, flush=True)
    time.sleep(0.1)
'''


def test_an_insider_with_one_robots_keys_speaks_only_for_itself(tmp_path, ros_env,
                                                               rclpy_context):
    out = tmp_path / 'run'
    iterations = 6
    # Held paused until the insider is sending: on a loaded machine a short run could
    # otherwise end before the insider has started.
    proc = _launch(out, ros_env, '--set', f'learning.iterations={iterations}',
                   '--set', 'faults.liars=[1]', '--set', 'faults.lie=poison',
                   '--set', 'optimiser.confirm_runs=1', '--set', 'bridge.start_paused=true')
    insider_log = tmp_path / 'insider.log'
    insider = subprocess.Popen([sys.executable, '-c', INSIDER, str(out), str(iterations)],
                               env=_env(ros_env), stdout=subprocess.DEVNULL,
                               stderr=open(insider_log, 'w'), start_new_session=True)
    try:
        pause = _Pause(rclpy_context, out)
        deadline = time.monotonic() + 180
        while ('insider: sending' not in insider_log.read_text()
               and insider.poll() is None and time.monotonic() < deadline):
            time.sleep(0.1)
        assert 'insider: sending' in insider_log.read_text(), insider_log.read_text()
        pause(False)
        pause.close()
        log = _finish(proc, timeout=480)
    finally:
        os.killpg(insider.pid, signal.SIGKILL)
        insider.wait()
    assert insider.returncode == -signal.SIGKILL, (tmp_path / 'insider.log').read_text()
    assert proc.returncode == 0, log
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['complete'] is True and summary['robots_failed'] == [], summary
    for k in (0, 2):
        rej = summary['rejections'][f'robot_{k}']
        # Signed by robot_1 for another robot: bad signature; far ahead: dropped unchecked.
        assert rej['pbest_bad_tag'] > 0 and rej['pbest_ahead'] > 0, rej
        assert rej['pbest_replayed'] == 0, rej     # no real message taken for a replay
    assert summary['bridge']['status_rejected'] > 0, summary['bridge']
    # The real senders were heard to the end: every robot's final pool holds all three
    # robots' personal bests, and every robot re-tested and final-tested.
    for k in range(3):
        final = _records(out, k)[-1]
        assert final['type'] == 'final', final
        assert {c['robot'] for c in final['pool']} == {'robot_0', 'robot_1', 'robot_2'}, final
    assert summary['selected']['by'] == 'retest', summary['selected']
    assert any(v != 0.0 for v in summary['best_position'])     # not the all-zero controller
    assert 'pbest_ahead' in log and 'bridge status_rejected' in log, log
